// The recordings: the format a path and --format choose, and a MAT file written from known
// samples read back value by value (matio's reader; tests/integration/mat_vs_csv.py reads the
// daemon's files with h5py instead).
#include <fmt/format.h>
#include <gtest/gtest.h>
#include <hdf5.h>
#include <matio.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <random>
#include <sstream>
#include <stdexcept>
#include <tuple>

#include "suspftc/io/csv_recorder.hpp"
#include "suspftc/io/instant_digits.hpp"
#include "suspftc/io/mat_recorder.hpp"
#include "suspftc/io/recorder.hpp"
#include "suspftc/util/sample_time.hpp"

namespace suspftc {
namespace {

std::filesystem::path temp_path(const std::string& name) {
  // One folder per process: two builds' tests running at once do not share files.
  static const auto dir =
      std::filesystem::temp_directory_path() / ("suspftc_recorder_" + std::to_string(getpid()));
  std::filesystem::create_directories(dir);
  return dir / name;
}

// The folder goes when the tests are done (in the test process only: a forked child that
// exits runs no test environment's TearDown).
struct RemoveTempFolder : testing::Environment {
  void TearDown() override {
    std::error_code ignored;
    std::filesystem::remove_all(temp_path("").parent_path(), ignored);
  }
};
[[maybe_unused]] testing::Environment* const g_remove_temp_folder =
    testing::AddGlobalTestEnvironment(new RemoveTempFolder);

// Row k's values: distinct in every field, so a value in the wrong row or column shows.
Sample sample(std::uint64_t k) {
  Sample s;
  s.step = 10 * k;
  s.t_s = static_cast<double>(10 * k) * 1e-4;
  for (int i = 0; i < kNumStates; ++i) {
    s.x[i] = 1000.0 * static_cast<double>(k) + i + 0.25;
    s.y[i] = -1000.0 * static_cast<double>(k) - i - 0.5;
  }
  s.accel = {0.1 * static_cast<double>(k), 0.2 * static_cast<double>(k),
             0.3 * static_cast<double>(k)};
  for (int c = 0; c < kNumCorners; ++c) {
    s.actuator_force_n[c] = 100.0 * static_cast<double>(k) + c;
    s.desired_force_n[c] = 200.0 * static_cast<double>(k) + c;
    s.servo_input_m[c] = 1e-3 * static_cast<double>(k) + 1e-6 * c;
    s.road_height_m[c] = -1e-2 * static_cast<double>(k) - 1e-5 * c;
  }
  s.estimate.z_m = 1.0 / (1.0 + static_cast<double>(k));  // not a short decimal
  s.estimate.zd_m_s = std::sqrt(static_cast<double>(k));
  s.mode = k < 5 ? ControllerMode::kPassive
                 : (k < 20 ? ControllerMode::kSmc : ControllerMode::kExternal);
  // A heave breakdown from row 8 to 15, a bypassed rr actuator from row 12; the supervisor
  // follows; the rr spool at its limit in rows 3 and 17.
  if (k >= 8 && k < 16) s.faults[static_cast<std::size_t>(SensorId::kHeave)] = 1;
  if (k >= 12)
    s.actuator_faults[2] =
        static_cast<std::uint8_t>(1u << static_cast<int>(ActuatorFaultKind::kBypass));
  s.ftc.action = k >= 8 && k < 16 ? FtcAction::kHeaveObserver : FtcAction::kNominal;
  s.ftc.heave_substituted = k >= 8 && k < 16;
  s.ftc.substituted = s.ftc.heave_substituted ? 1u << static_cast<int>(SensorId::kHeave) : 0u;
  if (k == 3 || k == 17) s.saturated_sensors = 1u << static_cast<int>(SensorId::kSpoolRr);
  return s;
}

struct MatFile {
  explicit MatFile(const std::filesystem::path& p) : mat(Mat_Open(p.c_str(), MAT_ACC_RDONLY)) {}
  ~MatFile() {
    if (mat) Mat_Close(mat);
  }
  struct Free {
    void operator()(matvar_t* v) const { Mat_VarFree(v); }
  };
  std::unique_ptr<matvar_t, Free> read(const char* name) const {
    return std::unique_ptr<matvar_t, Free>(Mat_VarRead(mat, name));
  }
  mat_t* mat;
};

std::string text_of(const matvar_t* v) {
  if (!v || v->class_type != MAT_C_CHAR || !v->data) return "";
  // Read back from HDF5, MATLAB's char is UTF-16; the recordings' texts are ASCII.
  if (v->data_type == MAT_T_UINT16 || v->data_type == MAT_T_UTF16) {
    const auto* c = static_cast<const std::uint16_t*>(v->data);
    return std::string(c, c + v->nbytes / 2);
  }
  return std::string(static_cast<const char*>(v->data), v->nbytes);
}

std::vector<std::string> cellstr_of(const matvar_t* v) {
  std::vector<std::string> out;
  if (!v || v->class_type != MAT_C_CELL) return out;
  const std::size_t n = v->dims[0] * v->dims[1];
  for (std::size_t i = 0; i < n; ++i)
    out.push_back(text_of(Mat_VarGetCell(const_cast<matvar_t*>(v), static_cast<int>(i))));
  return out;
}

TEST(RecordFormat, ChosenByExtensionUnlessRequested) {
  EXPECT_EQ(record_format_for("run.csv", std::nullopt), RecordFormat::kCsv);
  EXPECT_EQ(record_format_for("run", std::nullopt), RecordFormat::kCsv);
  EXPECT_EQ(record_format_for("run.mat", std::nullopt), RecordFormat::kMat);
  EXPECT_EQ(record_format_for("dir/.mat", std::nullopt), RecordFormat::kMat);
  EXPECT_EQ(record_format_for("run.bin", std::string("mat")), RecordFormat::kMat);
  EXPECT_EQ(record_format_for("run.mat", std::string("mat")), RecordFormat::kMat);
  EXPECT_EQ(record_format_for("run.txt", std::string("csv")), RecordFormat::kCsv);
}

TEST(RecordFormat, AnUnknownOrContradictingFormatIsRefusedWithWhatIsExpected) {
  try {
    record_format_for("run.csv", std::string("xls"));
    FAIL() << "xls accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(),
                 "--format: 'xls' is not a record format (or mat73); expected one of: csv, mat, "
                 "mat5");
  }
  try {
    record_format_for("run.mat", std::string("csv"));
    FAIL() << "csv into a .mat name accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(),
                 "--format csv: the file run.mat is named .mat; expected a CSV name or --format "
                 "mat");
  }
}

TEST(MatRecorder, AnUnwritablePathIsNamedWithTheReason) {
  for (auto format : {RecordFormat::kMat, RecordFormat::kCsv}) {
    try {
      make_recorder("/nonexistent-dir/run.mat", format);
      FAIL() << "opened";
    } catch (const std::runtime_error& e) {
      EXPECT_STREQ(e.what(),
                   "cannot open record file /nonexistent-dir/run.mat: No such file or directory");
    }
  }
}

// Every value of known samples, read back from a file of `version`.
void expect_known_samples_read_back(MatRecorder::Version version) {
  const auto path = temp_path(version == MatRecorder::Version::kMat5 ? "known5.mat" : "known.mat");
  constexpr std::uint64_t kRows = 25;  // chunks of 7: three whole ones and a short one
  RecordingInfo info;
  info.source = "test";
  info.vehicle_id = "car7";
  info.sample_period_s = 1e-4;
  info.scenario = "paper-active";
  info.scenario_file = "scenarios/paper/active.yaml";
  info.seed = 18446744073709551615u;  // a seed needs all 64 bits
  info.overrides = {"duration_s=2", "seed=3"};
  {
    MatRecorder rec(path.string(), info, 7, version);
    for (std::uint64_t k = 0; k < kRows; ++k) {
      rec.write(sample(k));
      if (k == 10) rec.flush();  // a short chunk in the middle too
    }
    rec.comment("gap: after step 10 came step 30 (expected 20)");
    rec.comment("gaps: elsewhere none");
    EXPECT_EQ(rec.rows(), kRows);
    rec.close();
  }
  MatFile f(path);
  ASSERT_NE(f.mat, nullptr);
  EXPECT_EQ(Mat_GetVersion(f.mat),
            version == MatRecorder::Version::kMat5 ? MAT_FT_MAT5 : MAT_FT_MAT73);

  auto expect_matrix = [&](const char* name, std::size_t cols, auto value_of) {
    const auto v = f.read(name);
    ASSERT_NE(v, nullptr) << name;
    ASSERT_EQ(v->rank, 2) << name;
    ASSERT_EQ(v->dims[0], kRows) << name;
    ASSERT_EQ(v->dims[1], cols) << name;
    for (std::uint64_t k = 0; k < kRows; ++k) {
      for (std::size_t j = 0; j < cols; ++j) {
        const Sample s = sample(k);
        ASSERT_EQ(value_of(v.get(), k + j * kRows), value_of(s, j))
            << name << " row " << k << " col " << j;
      }
    }
  };
  // value_of(matvar, index) reads the file; value_of(sample, column) is what was written.
  struct Real {
    double (*of)(const Sample&, std::size_t);
    double operator()(const matvar_t* v, std::size_t i) const {
      EXPECT_EQ(v->class_type, MAT_C_DOUBLE);
      return static_cast<const double*>(v->data)[i];
    }
    double operator()(const Sample& s, std::size_t j) const { return of(s, j); }
  };
  // t is the sample instant as printed ("0.0090"), not step * Ts (0.009000000000000001).
  expect_matrix("t", 1, Real{[](const Sample& s, std::size_t) {
                  return std::stod(sample_instant(s.step, 1e-4));
                }});
  EXPECT_NE(std::stod(sample_instant(90, 1e-4)), 90 * 1e-4) << "an instant that shows the rounding";
  expect_matrix("x", 22,
                Real{[](const Sample& s, std::size_t j) { return s.x[static_cast<int>(j)]; }});
  expect_matrix("y", 22,
                Real{[](const Sample& s, std::size_t j) { return s.y[static_cast<int>(j)]; }});
  expect_matrix("zdd", 1, Real{[](const Sample& s, std::size_t) { return s.accel.heave_m_s2; }});
  expect_matrix("thetadd", 1,
                Real{[](const Sample& s, std::size_t) { return s.accel.pitch_rad_s2; }});
  expect_matrix("phidd", 1, Real{[](const Sample& s, std::size_t) { return s.accel.roll_rad_s2; }});
  expect_matrix("f", 4, Real{[](const Sample& s, std::size_t j) {
                  return s.actuator_force_n[static_cast<int>(j)];
                }});
  expect_matrix("fd", 4, Real{[](const Sample& s, std::size_t j) {
                  return s.desired_force_n[static_cast<int>(j)];
                }});
  expect_matrix("u", 4, Real{[](const Sample& s, std::size_t j) {
                  return s.servo_input_m[static_cast<int>(j)];
                }});
  expect_matrix("zr", 4, Real{[](const Sample& s, std::size_t j) {
                  return s.road_height_m[static_cast<int>(j)];
                }});
  expect_matrix("zhat", 1, Real{[](const Sample& s, std::size_t) { return s.estimate.z_m; }});
  expect_matrix("zdhat", 1, Real{[](const Sample& s, std::size_t) { return s.estimate.zd_m_s; }});
  struct Step {
    std::uint64_t operator()(const matvar_t* v, std::size_t i) const {
      EXPECT_EQ(v->class_type, MAT_C_UINT64);
      return static_cast<const std::uint64_t*>(v->data)[i];
    }
    std::uint64_t operator()(const Sample& s, std::size_t) const { return s.step; }
  };
  expect_matrix("step", 1, Step{});

  // The text columns: codes into their legends, legend(code) the CSV's text.
  auto expect_text = [&](const char* name, auto text_of_sample) -> std::vector<std::string> {
    const auto codes = f.read(name);
    const auto legend = cellstr_of(f.read((std::string(name) + "_legend").c_str()).get());
    if (!codes || codes->class_type != MAT_C_INT32 || codes->dims[0] != kRows) {
      ADD_FAILURE() << name << ": not a " << kRows << " x 1 int32 variable";
      return {};
    }
    for (std::uint64_t k = 0; k < kRows; ++k) {
      const std::int32_t code = static_cast<const std::int32_t*>(codes->data)[k];
      if (code < 1 || code > static_cast<std::int32_t>(legend.size())) {
        ADD_FAILURE() << name << " row " << k << ": code " << code << " outside its legend";
        continue;
      }
      EXPECT_EQ(legend[static_cast<std::size_t>(code - 1)], text_of_sample(sample(k)))
          << name << " row " << k;
    }
    return legend;
  };
  EXPECT_EQ(expect_text("mode", [](const Sample& s) { return std::string(to_string(s.mode)); }),
            (std::vector<std::string>{"passive", "smc", "external"}));
  EXPECT_EQ(
      expect_text("faults",
                  [](const Sample& s) { return describe_faults(s.faults, s.actuator_faults); }),
      (std::vector<std::string>{"none", "heave:breakdown", "heave:breakdown;actuator_rr:bypass",
                                "actuator_rr:bypass"}));
  EXPECT_EQ(expect_text("ftc", [](const Sample& s) { return describe(s.ftc); }),
            (std::vector<std::string>{"nominal", "heave->observer"}));
  EXPECT_EQ(expect_text("saturated",
                        [](const Sample& s) { return describe_saturation(s.saturated_sensors); }),
            (std::vector<std::string>{"none", "spool_rr"}));
  EXPECT_EQ(cellstr_of(f.read("corners").get()),
            (std::vector<std::string>{"fr", "fl", "rr", "rl"}));
  // Every column named, with its unit: the CSV's.
  const auto columns = cellstr_of(f.read("columns").get());
  const auto units = cellstr_of(f.read("units").get());
  EXPECT_EQ(columns, csv_columns());
  ASSERT_EQ(units.size(), columns.size());
  EXPECT_EQ(units[1], "s");   // t
  EXPECT_EQ(units[4], "Pa");  // x3, P_fr
  EXPECT_EQ(units[18], "m");  // x17, z

  const auto meta = f.read("meta");
  ASSERT_NE(meta, nullptr);
  ASSERT_EQ(meta->class_type, MAT_C_STRUCT);
  auto field = [&](const char* name) { return Mat_VarGetStructFieldByName(meta.get(), name, 0); };
  EXPECT_EQ(text_of(field("format")), "suspftc recording 1");
  EXPECT_EQ(text_of(field("source")), "test");
  EXPECT_EQ(text_of(field("vehicle")), "car7");
  EXPECT_EQ(text_of(field("scenario")), "paper-active");
  EXPECT_EQ(text_of(field("scenario_file")), "scenarios/paper/active.yaml");
  EXPECT_FALSE(text_of(field("version")).empty());
  ASSERT_NE(field("seed"), nullptr);
  EXPECT_EQ(*static_cast<const std::uint64_t*>(field("seed")->data), 18446744073709551615u);
  EXPECT_EQ(*static_cast<const double*>(field("sample_period_s")->data), 1e-4);
  EXPECT_EQ(*static_cast<const std::uint64_t*>(field("rows")->data), kRows);
  EXPECT_EQ(cellstr_of(field("overrides")), (std::vector<std::string>{"duration_s=2", "seed=3"}));
  EXPECT_EQ(cellstr_of(field("comments")),
            (std::vector<std::string>{"gap: after step 10 came step 30 (expected 20)",
                                      "gaps: elsewhere none"}));
  EXPECT_EQ(cellstr_of(field("gaps")),
            (std::vector<std::string>{"gap: after step 10 came step 30 (expected 20)"}));
  EXPECT_EQ(text_of(field("stopped")), "");  // the recording was whole
}

TEST(MatRecorder, KnownSamplesReadBackValueByValueAcrossChunks) {
  expect_known_samples_read_back(MatRecorder::Version::kMat73);
}

TEST(MatRecorder, KnownSamplesReadBackValueByValueFromAMat5File) {
  expect_known_samples_read_back(MatRecorder::Version::kMat5);
}

// A MAT 7.3 variable is stored one recorder chunk per HDF5 chunk (columns x chunk rows): a
// chunk's rows are written once, as they are, and no chunk holds empty room. matio's appends
// chunked x by 16 x 256 (22 columns in 32, 1 000 rows over parts of eight chunks).
TEST(MatRecorder, AMat73VariableIsStoredInWholeChunksOfTheRecordersRows) {
  const auto path = temp_path("chunks.mat");
  constexpr std::uint64_t kRows = 5000;
  {
    RecordingInfo info;
    info.sample_period_s = 1e-4;
    MatRecorder rec(path.string(), info, 1000);
    for (std::uint64_t k = 0; k < kRows; ++k) rec.write(sample(k));
    rec.close();
  }
  const hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  ASSERT_GE(file, 0);
  for (const auto& [name, cols, element_bytes] :
       {std::tuple{"x", 22, 8}, std::tuple{"t", 1, 8}, std::tuple{"residual", kNumResiduals, 8},
        std::tuple{"step", 1, 8}, std::tuple{"mode", 1, 4}}) {
    const hid_t dataset = H5Dopen2(file, name, H5P_DEFAULT);
    ASSERT_GE(dataset, 0) << name;
    const hid_t dcpl = H5Dget_create_plist(dataset);
    hsize_t chunk[2] = {0, 0};
    EXPECT_EQ(H5Pget_chunk(dcpl, 2, chunk), 2) << name;
    EXPECT_EQ(chunk[0], static_cast<hsize_t>(cols)) << name;  // HDF5 holds x transposed
    EXPECT_EQ(chunk[1], 1000u) << name;
    // The bytes on disk are the values' own.
    EXPECT_EQ(H5Dget_storage_size(dataset),
              kRows * static_cast<hsize_t>(cols) * static_cast<hsize_t>(element_bytes))
        << name;
    H5Pclose(dcpl);
    H5Dclose(dataset);
  }
  H5Fclose(file);
}

// zlib gains ~7% on measured signals (full 64-bit doubles) at ~30 ms a MB: a MAT 5 file
// compresses only the variables it at least halves (steps, instants, codes), and stores the
// signals as they are, so that its close does not take many times the run.
TEST(MatRecorder, AMat5FileCompressesOnlyTheVariablesThatCompressionHalves) {
  const auto path = temp_path("compression5.mat");
  constexpr std::uint64_t kRows = 3000;
  std::mt19937_64 noise(7);
  std::normal_distribution<double> signal(0.0, 0.01);
  std::vector<Sample> written;
  {
    RecordingInfo info;
    info.sample_period_s = 1e-4;
    MatRecorder rec(path.string(), info, 1000, MatRecorder::Version::kMat5);
    for (std::uint64_t k = 0; k < kRows; ++k) {
      Sample s = sample(k);
      for (int i = 0; i < kNumStates; ++i) s.x[i] = signal(noise);
      rec.write(s);
      written.push_back(s);
    }
    rec.close();
  }
  MatFile f(path);
  ASSERT_NE(f.mat, nullptr);
  auto compression = [&](const char* name) {
    std::unique_ptr<matvar_t, MatFile::Free> v(Mat_VarReadInfo(f.mat, name));
    EXPECT_NE(v, nullptr) << name;
    return v ? v->compression : MAT_COMPRESSION_NONE;
  };
  EXPECT_EQ(compression("x"), MAT_COMPRESSION_NONE);
  EXPECT_EQ(compression("step"), MAT_COMPRESSION_ZLIB);
  EXPECT_EQ(compression("t"), MAT_COMPRESSION_ZLIB);
  EXPECT_EQ(compression("mode"), MAT_COMPRESSION_ZLIB);
  EXPECT_EQ(compression("columns"), MAT_COMPRESSION_ZLIB);
  // Either way every value reads back.
  const auto x = f.read("x");
  ASSERT_NE(x, nullptr);
  ASSERT_EQ(x->dims[0], kRows);
  const auto* values = static_cast<const double*>(x->data);
  for (std::uint64_t k = 0; k < kRows; ++k) {
    for (int i = 0; i < kNumStates; ++i)
      ASSERT_EQ(values[k + static_cast<std::uint64_t>(i) * kRows], written[k].x[i]) << k;
  }
  const auto step = f.read("step");
  ASSERT_NE(step, nullptr);
  EXPECT_EQ(static_cast<const std::uint64_t*>(step->data)[kRows - 1], written.back().step);
}

TEST(MatRecorder, ARecordingWithoutRowsHasEveryVariableEmpty) {
  const auto path = temp_path("empty.mat");
  make_recorder(path.string(), RecordFormat::kMat)->close();
  MatFile f(path);
  ASSERT_NE(f.mat, nullptr);
  for (const char* name : {"t", "step", "x", "y", "f", "mode", "faults"}) {
    const auto v = f.read(name);
    ASSERT_NE(v, nullptr) << name;
    EXPECT_EQ(v->dims[0], 0u) << name;
  }
  EXPECT_TRUE(cellstr_of(f.read("faults_legend").get()).empty());
}

TEST(MatRecorder, ARecorderThatDiesKeepsEveryWholeChunk) {
  // A SIGKILLed recorder runs no destructor: the child writes 2.5 chunks and _exits. HDF5 kept
  // the file's metadata in memory until closed, which left a file without a variable.
  const auto path = temp_path("died.mat");
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    auto* rec = new MatRecorder(path.string(), {}, 1000);  // never deleted: no close
    for (std::uint64_t k = 0; k < 2500; ++k) rec->write(sample(k));
    _exit(0);
  }
  int status = 0;
  ASSERT_EQ(waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0);
  MatFile f(path);
  ASSERT_NE(f.mat, nullptr);
  const auto x = f.read("x");
  ASSERT_NE(x, nullptr);
  EXPECT_EQ(x->dims[0], 2000u);
  EXPECT_EQ(static_cast<const double*>(x->data)[1999], sample(1999).x[0]);
}

// HDF5's superblock (version 0, after matio's 512-byte user block): its end of allocation, an
// absolute offset, at byte 40 of the superblock.
std::uint64_t recorded_end_of_allocation(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  in.seekg(512 + 40);
  unsigned char b[8] = {};
  in.read(reinterpret_cast<char*>(b), 8);
  std::uint64_t v = 0;
  for (int i = 7; i >= 0; --i) v = (v << 8) | b[i];
  return v;
}

TEST(MatRecorder, EachChunksFlushLeavesAnEndOfAllocationPastWhatTheNextChunkAdds) {
  // HDF5 flushes a chunk's index before the superblock that records the file's new end of
  // allocation: a kill between the two left the newest chunk past the recorded end, and
  // readers refused it ("addr overflow"; measured 2 of 35 kills beside two CPU hogs). After
  // each chunk the recorder records an end that already covers the next chunk and the close
  // (the file extended to it), and the close trims the file to HDF5's own end. Without it the
  // end after the first chunk is that chunk's, short of the second.
  const auto path = temp_path("ahead.mat");
  std::uint64_t after_first = 0, size_after_first = 0;
  {
    MatRecorder rec(path.string(), {}, 100);
    for (std::uint64_t k = 0; k < 100; ++k) rec.write(sample(k));
    rec.flush();
    after_first = recorded_end_of_allocation(path);
    size_after_first = std::filesystem::file_size(path);
    for (std::uint64_t k = 100; k < 200; ++k) rec.write(sample(k));
    rec.close();
  }
  const std::uint64_t closed = std::filesystem::file_size(path);
  EXPECT_GE(size_after_first, after_first) << "a reader refuses an end past the file's size";
  EXPECT_GT(after_first, closed)
      << "the end recorded after the first chunk does not cover the second";
  EXPECT_EQ(recorded_end_of_allocation(path), closed) << "the close trims the file to HDF5's end";
  MatFile f(path);
  ASSERT_NE(f.mat, nullptr);
  const auto x = f.read("x");
  ASSERT_NE(x, nullptr);
  EXPECT_EQ(x->dims[0], 200u);
}

TEST(MatRecorder, AFileThatHdf5CannotHoldIsRefusedAtOnce) {
  try {
    MatRecorder rec("/dev/full", {}, 4);
    FAIL() << "/dev/full taken";
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(),
                 "cannot open record file /dev/full: not writable as a MAT 7.3 (HDF5) file");
  }
}

TEST(MatRecorder, AFailedWriteNamesTheFileAndTheProcessExitsCleanly) {
  // A full disk that HDF5 meets itself (the space check off), in a child: files may grow to
  // 256 KiB (RLIMIT_FSIZE), then writes fail with EFBIG. The child's exit code says what it
  // saw; it exits through exit(), HDF5's exit handler and all, which crashed on the file a
  // failed close had left open (SIGSEGV).
  const auto path = temp_path("full.mat");
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    std::signal(SIGXFSZ, SIG_IGN);
    const rlimit limit{256 * 1024, 256 * 1024};
    if (setrlimit(RLIMIT_FSIZE, &limit) != 0) _exit(10);
    try {
      MatRecorder rec(path.string(), {}, 100, MatRecorder::Version::kMat73, 0);
      for (std::uint64_t k = 0; k < 100000; ++k) rec.write(sample(k));
      _exit(11);  // never refused
    } catch (const std::runtime_error& e) {
      const std::string expected = "write to record file " + path.string() + " failed: ";
      const std::string what = e.what();
      std::fprintf(stderr, "the full disk: %s\n", what.c_str());  // a variable, or the flush
      std::exit(what.rfind(expected, 0) == 0 ? 0 : 12);  // the recorder closed by its destructor
    }
  }
  int status = 0;
  ASSERT_EQ(waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFEXITED(status)) << "killed by signal " << WTERMSIG(status);
  EXPECT_EQ(WEXITSTATUS(status), 0) << "10: no limit, 11: never refused, 12: another message";
}

TEST(CsvRecorder, StillTheSameRowsThroughTheInterface) {
  const auto path = temp_path("rows.csv");
  {
    const auto rec = make_recorder(path.string(), RecordFormat::kCsv);
    for (std::uint64_t k = 0; k < 3; ++k) rec->write(sample(k));
    rec->comment("gaps: none");
    EXPECT_EQ(rec->rows(), 3u);
    rec->close();
  }
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  const std::string s = text.str();
  EXPECT_EQ(s.rfind("step,t,x1,", 0), 0u);
  EXPECT_NE(s.find("\n10,0.001,1000.25,"), std::string::npos) << s.substr(0, 400);
  EXPECT_EQ(s.substr(s.size() - 13), "# gaps: none\n");
}

std::string read_all(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) out.push_back(line);
  return out;
}

std::size_t fields_of(const std::string& line) {
  return static_cast<std::size_t>(std::count(line.begin(), line.end(), ',')) + 1;
}

// The child's full disk: files may grow to `bytes` (RLIMIT_FSIZE), then a write is short and
// the next fails with EFBIG, as on a full disk. False where the limit cannot be set.
bool limit_file_size(rlim_t bytes) {
  std::signal(SIGXFSZ, SIG_IGN);
  const rlimit limit{bytes, bytes};
  return setrlimit(RLIMIT_FSIZE, &limit) == 0;
}

TEST(CsvRecorder, TheHeaderSaysEveryUnitAndTIsTheSampleInstant) {
  const auto path = temp_path("units.csv");
  RecordingInfo info;
  info.sample_period_s = 1e-4;
  {
    CsvRecorder rec(path.string(), info);
    for (std::uint64_t k = 0; k < 10; ++k) rec.write(sample(k));
    rec.close();
  }
  const auto lines = lines_of(read_all(path));
  ASSERT_EQ(lines.size(), 12u);
  std::string units = "# units: ";
  for (const auto& c : record_columns()) units += (units.size() == 9 ? "" : ",") + c.unit;
  EXPECT_EQ(lines[1], units);
  EXPECT_EQ(fields_of(lines[1].substr(9)), csv_columns().size());
  EXPECT_EQ(lines[1].substr(0, 30), "# units: -,s,m,m/s,Pa,m,m,m/s,");
  // Row 9 is step 90: t = 0.0090, printed as the project prints it; the double 90 * 1e-4 is
  // 0.009000000000000001.
  EXPECT_EQ(lines[11].rfind("90,0.0090,", 0), 0u) << lines[11].substr(0, 40);
  // Every number is the shortest text that reads back as the very double.
  std::istringstream row(lines[11]);
  std::string field;
  for (int i = 0; i < 2 + kNumStates; ++i) std::getline(row, field, ',');
  EXPECT_EQ(std::stod(field), sample(9).x[kNumStates - 1]);
  EXPECT_EQ(field, "9021.25");
}

// The instants' digits that the CSV prints and a MAT file's t divides are those that printing
// gives (to_chars fixed: the exact binary value, rounded), for every step of long runs at
// the periods a scenario may have; where the arithmetic could differ it declines.
TEST(InstantDigits, AreThoseThatPrintingGivesForEveryStep) {
  std::uint64_t declined = 0, checked = 0;
  for (const double period : {1e-4, 1e-3, 2.5e-4, 5e-5, 0.5, 1.0, 1e-6, 0.002, 3e-4}) {
    const std::string one = sample_instant(1, period);
    const auto dot = one.find('.');
    const int decimals = dot == std::string::npos ? 0 : static_cast<int>(one.size() - dot - 1);
    auto check = [&](std::uint64_t step) {
      const double t = static_cast<double>(step) * period;
      char text[64];
      const auto end =
          std::to_chars(text, text + sizeof text, t, std::chars_format::fixed, decimals).ptr;
      const auto digits = instant_digits(step, period, decimals);
      ++checked;
      if (!digits) {
        ++declined;
        return;
      }
      std::string expected(text, end);
      expected.erase(std::remove(expected.begin(), expected.end(), '.'), expected.end());
      ASSERT_EQ(*digits, std::stoull(expected)) << "step " << step << " period " << period;
      double read = 0;
      std::from_chars(text, end, read);
      ASSERT_EQ(static_cast<double>(*digits) / kPow10[decimals], read)
          << "step " << step << " period " << period;
    };
    for (std::uint64_t step = 0; step < 200000; ++step) check(step);
    for (std::uint64_t step = 100000000; step < 100000000 + 20000; ++step) check(step);
  }
  // The fast arithmetic is the rule, the printing the exception.
  EXPECT_LT(declined, checked / 1000) << declined << " of " << checked;
}

TEST(CsvRecorder, AFullDiskLeavesNoPartOfARowAndSaysWhereItWasCut) {
  // The test seam: the file takes 100 100 bytes, as a disk with that much room would.
  const auto path = temp_path("budget.csv");
  RecordingInfo info;
  info.sample_period_s = 1e-4;
  CsvRecorder rec(path.string(), info, 16 * 1024, 100100);
  std::uint64_t k = 0;
  std::string error;
  try {
    for (; k < 100000; ++k) rec.write(sample(k));
  } catch (const std::runtime_error& e) {
    error = e.what();
  }
  EXPECT_EQ(error.rfind("write to record file " + path.string() + " failed: No space left", 0), 0u)
      << error;
  EXPECT_EQ(rec.failure(), error);
  EXPECT_THROW(rec.write(sample(k)), std::runtime_error);  // stopped: no row after the cut
  EXPECT_THROW(rec.close(), std::runtime_error);
  const std::string text = read_all(path);
  EXPECT_LE(text.size(), 100100u);
  const auto lines = lines_of(text);
  ASSERT_GE(lines.size(), 4u);
  EXPECT_EQ(text.back(), '\n');
  EXPECT_EQ(lines.back(),
            fmt::format("# truncated: No space left on device after {} rows", rec.rows()));
  EXPECT_EQ(lines.size(), rec.rows() + 3);
  for (std::size_t i = 2; i + 1 < lines.size(); ++i) {
    ASSERT_EQ(fields_of(lines[i]), csv_columns().size()) << "line " << i + 1;
    EXPECT_EQ(lines[i].rfind(std::to_string(10 * (i - 2)) + ",", 0), 0u) << "line " << i + 1;
  }
}

TEST(CsvRecorder, AShortWriteOfTheKernelIsCutBackToTheLastWholeRow) {
  // The real thing: RLIMIT_FSIZE makes the kernel take part of a chunk, then refuse.
  const auto path = temp_path("short.csv");
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    if (!limit_file_size(200 * 1000 + 7)) _exit(10);
    try {
      RecordingInfo info;
      info.sample_period_s = 1e-4;
      CsvRecorder rec(path.string(), info, 64 * 1024);
      for (std::uint64_t k = 0; k < 100000; ++k) rec.write(sample(k));
      _exit(11);
    } catch (const std::runtime_error& e) {
      _exit(std::string(e.what()).find("File too large") != std::string::npos ? 0 : 12);
    }
  }
  int status = 0;
  ASSERT_EQ(waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFEXITED(status));
  ASSERT_EQ(WEXITSTATUS(status), 0) << "10: no limit, 11: never refused, 12: another message";
  const std::string text = read_all(path);
  const auto lines = lines_of(text);
  ASSERT_GE(lines.size(), 4u);
  EXPECT_EQ(text.back(), '\n');
  EXPECT_EQ(lines.back().rfind("# truncated: File too large after ", 0), 0u) << lines.back();
  for (std::size_t i = 2; i + 1 < lines.size(); ++i)
    ASSERT_EQ(fields_of(lines[i]), csv_columns().size()) << "line " << i + 1;
}

TEST(CsvRecorder, AKilledRecorderLeavesWholeRowsOnly) {
  const auto path = temp_path("killed.csv");
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    auto* rec = new CsvRecorder(path.string(), {}, 8 * 1024);  // never deleted: no close
    for (std::uint64_t k = 0; k < 2500; ++k) rec->write(sample(k));
    _exit(0);
  }
  int status = 0;
  ASSERT_EQ(waitpid(child, &status, 0), child);
  const auto lines = lines_of(read_all(path));
  ASSERT_GT(lines.size(), 1000u);  // the chunks written
  for (std::size_t i = 2; i < lines.size(); ++i)
    ASSERT_EQ(fields_of(lines[i]), csv_columns().size()) << "line " << i + 1;
}

TEST(MatRecorder, AFileSystemAboutToBeFullStopsTheRecordingWithTheFileWhole) {
  // HDF5 that meets a full disk writes its superblock and not its data: no reader opens the
  // file ("truncated file"). The recorder checks the room before each chunk and stops while
  // the file can still be completed, legends and meta and all.
  const auto path = temp_path("almost-full.mat");
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    if (!limit_file_size(1024 * 1024)) _exit(10);
    std::string what;
    {
      MatRecorder rec(path.string(), {}, 500);
      try {
        for (std::uint64_t k = 0; k < 100000; ++k) rec.write(sample(k));
        _exit(11);
      } catch (const std::runtime_error& e) {
        what = e.what();
      }
      try {
        rec.close();
        _exit(13);  // the close must say it too
      } catch (const std::runtime_error& e) {
        if (what != e.what()) _exit(14);
      }
    }
    std::fprintf(stderr, "the stop: %s\n", what.c_str());
    std::exit(what.find("almost full") != std::string::npos ? 0 : 12);
  }
  int status = 0;
  ASSERT_EQ(waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFEXITED(status)) << "killed by signal " << WTERMSIG(status);
  ASSERT_EQ(WEXITSTATUS(status), 0) << "10: no limit, 11: never stopped, 12: another message";
  MatFile f(path);
  ASSERT_NE(f.mat, nullptr);
  const auto x = f.read("x");
  ASSERT_NE(x, nullptr);
  ASSERT_GE(x->dims[0], 500u);
  EXPECT_EQ(x->dims[0] % 500, 0u);  // whole chunks
  const std::size_t n = x->dims[0];
  EXPECT_EQ(static_cast<const double*>(x->data)[n - 1], sample(n - 1).x[0]);
  const auto meta = f.read("meta");
  ASSERT_NE(meta, nullptr);
  EXPECT_EQ(
      *static_cast<const std::uint64_t*>(Mat_VarGetStructFieldByName(meta.get(), "rows", 0)->data),
      n);
  EXPECT_NE(text_of(Mat_VarGetStructFieldByName(meta.get(), "stopped", 0)).find("almost full"),
            std::string::npos);
  EXPECT_FALSE(cellstr_of(f.read("faults_legend").get()).empty());
}

TEST(MatRecorder, AKilledMat5RecorderLeavesAReadableFileWithItsColumnsAndNoRows) {
  // MAT 5 cannot grow a variable: its rows are written at close. A kill before leaves the
  // header and the column names: a file that loads, with no rows.
  const auto path = temp_path("killed5.mat");
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    auto* rec = new MatRecorder(path.string(), {}, 100, MatRecorder::Version::kMat5);
    for (std::uint64_t k = 0; k < 250; ++k) rec->write(sample(k));
    _exit(0);
  }
  int status = 0;
  ASSERT_EQ(waitpid(child, &status, 0), child);
  MatFile f(path);
  ASSERT_NE(f.mat, nullptr);
  EXPECT_EQ(cellstr_of(f.read("columns").get()), csv_columns());
  EXPECT_EQ(f.read("x"), nullptr);
}

TEST(Recorder, TheWriterThreadKeepsEverySampleInOrderWithTheComments) {
  // More chunks than the queue holds: write() waits for the writer, nothing is dropped.
  const auto path = temp_path("threaded.csv");
  constexpr std::uint64_t kRows = 30000;
  {
    const auto rec = make_recorder(path.string(), RecordFormat::kCsv);
    for (std::uint64_t k = 0; k < kRows; ++k) {
      rec->write(sample(k));
      if (k == 4999) rec->comment("after row 4999");
    }
    rec->flush();
    EXPECT_EQ(rec->rows(), kRows);
    rec->comment("gaps: none");
    rec->close();
    EXPECT_EQ(rec->failure(), std::nullopt);
  }
  const auto lines = lines_of(read_all(path));
  ASSERT_EQ(lines.size(), kRows + 4);
  EXPECT_EQ(lines[2 + 5000], "# after row 4999");
  EXPECT_EQ(lines[2 + 5001].rfind("50000,", 0), 0u);
  EXPECT_EQ(lines[kRows + 2].rfind(std::to_string(10 * (kRows - 1)) + ",", 0), 0u);
  EXPECT_EQ(lines.back(), "# gaps: none");
}

// A burst the writer cannot keep up with: the loop thread formats CSV chunks itself while the
// queue is full. The file is the very bytes the writer alone writes, its text columns (which
// each formatter keeps) and comments included, in order.
TEST(Recorder, ACsvWhoseRowsBothThreadsFormatIsTheSameBytesAsOneWriters) {
  constexpr std::uint64_t kRows = 40000;  // 39 chunks, the queue 8
  RecordingInfo info;
  info.sample_period_s = 1e-4;
  const auto threaded = temp_path("both-threads.csv"), direct = temp_path("one-thread.csv");
  for (const auto& [path, rec] :
       {std::pair{threaded, make_recorder(threaded.string(), RecordFormat::kCsv, info)},
        std::pair{direct, make_direct_recorder(direct.string(), RecordFormat::kCsv, info)}}) {
    for (std::uint64_t k = 0; k < kRows; ++k) {
      rec->write(sample(k));
      if (k % 7000 == 6999) rec->comment(fmt::format("after row {}", k));
    }
    EXPECT_EQ(rec->rows(), kRows) << path;
    rec->close();
  }
  const std::string one = read_all(direct), both = read_all(threaded);
  EXPECT_EQ(lines_of(one).size(), kRows + 2 + 5);
  EXPECT_TRUE(one == both)
      << "the files differ from byte "
      << std::mismatch(one.begin(), one.end(), both.begin(), both.end()).first - one.begin();
}

TEST(Recorder, AFailedWriteOnTheWriterThreadStopsTheRecordingAndCloseSaysIt) {
  const auto path = temp_path("threaded-full.csv");
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    if (!limit_file_size(300 * 1000)) _exit(10);
    RecordingInfo info;
    info.sample_period_s = 1e-4;
    const auto rec = make_recorder(path.string(), RecordFormat::kCsv, info);
    // The writer meets the failure; the loop hears of it at a later write (the queue's
    // chunks), and at every write after.
    const std::string expected =
        "write to record file " + path.string() + " failed: File too large";
    std::string first;
    std::uint64_t k = 0;
    try {
      for (; k < 100000; ++k) rec->write(sample(k));
    } catch (const std::runtime_error& e) {
      first = e.what();
    }
    if (first.rfind(expected, 0) != 0) _exit(11);
    try {
      rec->write(sample(k));
      _exit(14);
    } catch (const std::runtime_error& e) {
      if (e.what() != first) _exit(15);
    }
    try {
      rec->close();
      _exit(12);
    } catch (const std::runtime_error& e) {
      const std::string what = e.what();
      std::fprintf(stderr, "the stop: %s\n", what.c_str());
      const bool counted = what.find(fmt::format("the recording stopped after {} rows: ",
                                                 rec->rows())) != std::string::npos;
      std::exit(what.rfind(expected, 0) == 0 && counted && rec->failure() ? 0 : 13);
    }
  }
  int status = 0;
  ASSERT_EQ(waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFEXITED(status)) << "killed by signal " << WTERMSIG(status);
  ASSERT_EQ(WEXITSTATUS(status), 0)
      << "10: no limit, 11: write never refused, 12: close did not, 13: another message, 14: a "
         "write after the failure taken, 15: said otherwise";
  const auto lines = lines_of(read_all(path));
  EXPECT_EQ(lines.back().rfind("# truncated: File too large after ", 0), 0u) << lines.back();
}

}  // namespace
}  // namespace suspftc
