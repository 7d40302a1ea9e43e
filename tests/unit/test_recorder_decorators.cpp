// The recording's rate, size limit and parts (io/recorder_decorators.hpp) on real CSV and MAT
// files in a scratch folder, read back line by line.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "suspftc/io/recorder_decorators.hpp"
#include "suspftc/util/sample_time.hpp"

namespace suspftc {
namespace {

class Decorators : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("suspftc_decorators_" +
            std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()) + "_" +
            std::to_string(getpid()));
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::filesystem::path dir_;
};

Sample sample(std::uint64_t step) {
  Sample s;
  s.step = step;
  s.t_s = static_cast<double>(step) * 1e-4;
  s.x[0] = static_cast<double>(step);
  return s;
}

RecordingInfo info() {
  RecordingInfo i;
  i.source = "test";
  i.vehicle_id = "car1";
  i.sample_period_s = 1e-4;
  return i;
}

std::vector<std::string> lines_of(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::vector<std::string> out;
  for (std::string l; std::getline(in, l);) out.push_back(l);
  return out;
}

// The step of each row of a CSV file (its lines not starting with "#", after the header).
std::vector<std::uint64_t> steps_of(const std::filesystem::path& p) {
  std::vector<std::uint64_t> steps;
  const auto lines = lines_of(p);
  for (std::size_t i = 1; i < lines.size(); ++i)
    if (lines[i].rfind("#", 0) != 0) steps.push_back(std::stoull(lines[i]));
  return steps;
}

TEST(ByteSize, ReadsUnitsAndRefusesTheRest) {
  EXPECT_EQ(parse_byte_size("500000", "--max-size"), 500000u);
  EXPECT_EQ(parse_byte_size("10M", "--max-size"), 10u << 20);
  EXPECT_EQ(parse_byte_size("2G", "--max-size"), 2ull << 30);
  EXPECT_EQ(parse_byte_size("1.5GiB", "--max-size"), 3ull << 29);
  EXPECT_EQ(parse_byte_size("10MB", "--max-size"), 10000000u);
  EXPECT_EQ(parse_byte_size("64k", "--max-size"), 65536u);
  for (const char* bad : {"", "0", "M", "10X", "1..5M", "-1", "10 M", "0.1B"}) {
    try {
      parse_byte_size(bad, "--split-size");
      ADD_FAILURE() << "accepted '" << bad << "'";
    } catch (const std::invalid_argument& e) {
      EXPECT_EQ(std::string(e.what()).rfind(std::string("--split-size ") + bad + ": expected", 0),
                0u)
          << e.what();
    }
  }
}

TEST(Rate, AWholeDivisorOfTheStreamOrARefusalNamingTheNearest) {
  // 10 kHz samples, every one in the stream (suspd --record).
  EXPECT_EQ(decimation_steps(1000, 1e-4, 1, "--rate"), 10u);
  EXPECT_EQ(decimation_steps(10000, 1e-4, 1, "--rate"), 1u);
  EXPECT_EQ(decimation_steps(333, 1e-4, 1, "--rate"), 30u);  // 333.33 Hz: within 1%
  // A stream of every 10th sample (--publish-rate 1000): strides in steps, multiples of 10.
  EXPECT_EQ(decimation_steps(100, 1e-4, 10, "--rate"), 100u);
  EXPECT_EQ(decimation_steps(1000, 1e-4, 10, "--rate"), 10u);
  for (const double bad : {2000.0, 3000.0, 0.0, -5.0}) {
    try {
      decimation_steps(bad, 1e-4, 10, "--rate");
      ADD_FAILURE() << "accepted " << bad;
    } catch (const std::invalid_argument& e) {
      EXPECT_EQ(std::string(e.what()).rfind("--rate ", 0), 0u) << e.what();
    }
  }
  try {
    decimation_steps(300, 1e-4, 10, "--rate");  // 1000/3 = 333 Hz, 11% off
    ADD_FAILURE();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("333.333 Hz (one sample in 3) or 250 Hz (one in 4)"),
              std::string::npos)
        << e.what();
  }
}

TEST_F(Decorators, DecimationKeepsTheStepNumbers) {
  const auto path = dir_ / "run.csv";
  {
    auto rec = make_recorder(path.string(), RecordFormat::kCsv, info(), 10, {});
    for (std::uint64_t k = 0; k <= 100; ++k) rec->write(sample(k));
    EXPECT_EQ(rec->rows(), 11u);
    rec->close();
  }
  const std::vector<std::uint64_t> expected{0, 10, 20, 30, 40, 50, 60, 70, 80, 90, 100};
  EXPECT_EQ(steps_of(path), expected);
}

TEST_F(Decorators, MaxSizeStopsWithAMarkerAfterTheRowThatReachesIt) {
  const auto path = dir_ / "run.csv";
  const std::uint64_t max = 64 * 1024;
  std::uint64_t rows = 0;
  {
    SplitOptions o;
    o.max_bytes = max;
    auto rec = make_recorder(path.string(), RecordFormat::kCsv, info(), 1, o);
    for (std::uint64_t k = 0; k < 100000 && !rec->full(); ++k) rec->write(sample(k));
    EXPECT_TRUE(rec->full());
    rows = rec->rows();
    rec->write(sample(200000));  // after the limit: not written
    EXPECT_EQ(rec->rows(), rows);
    rec->comment("gaps: none");  // comments still are
    rec->close();
  }
  const auto lines = lines_of(path);
  ASSERT_GE(lines.size(), 4u);
  const std::string& marker = lines[lines.size() - 2];
  EXPECT_EQ(marker.rfind("# max-size reached: ", 0), 0u) << marker;
  EXPECT_NE(marker.find("(--max-size 65536) after step " + std::to_string(rows - 1)),
            std::string::npos)
      << marker;
  EXPECT_EQ(lines.back(), "# gaps: none");
  EXPECT_EQ(steps_of(path).size(), rows);
  // Passed by less than a row (+ the two comments); the row before did not reach it.
  const std::uint64_t size = std::filesystem::file_size(path);
  const std::uint64_t tail = marker.size() + lines.back().size() + 2;
  const std::uint64_t last_row = lines[lines.size() - 3].size() + 1;
  EXPECT_GE(size - tail, max);
  EXPECT_LT(size - tail - last_row, max);
  EXPECT_FALSE(std::filesystem::exists(SplittingRecorder::index_path(path.string())));
}

TEST_F(Decorators, SplitBySizeNumbersThePartsAndListsThemInTheIndex) {
  const auto path = dir_ / "run.csv";
  const std::uint64_t part = 32 * 1024;
  {
    SplitOptions o;
    o.part_bytes = part;
    auto rec = make_recorder(path.string(), RecordFormat::kCsv, info(), 1, o);
    for (std::uint64_t k = 0; k < 3000; ++k) rec->write(sample(k));
    rec->comment("gaps: none");
    rec->close();
  }
  EXPECT_FALSE(std::filesystem::exists(path));  // only the parts
  const auto index = lines_of(dir_ / "run_index.csv");
  ASSERT_GE(index.size(), 3u);
  EXPECT_EQ(index[0], "part,file,rows,first_step,last_step,first_t_s,last_t_s");
  std::uint64_t next = 0;
  for (std::size_t i = 1; i < index.size(); ++i) {
    std::stringstream in(index[i]);
    std::vector<std::string> f;
    for (std::string c; std::getline(in, c, ',');) f.push_back(c);
    ASSERT_EQ(f.size(), 7u) << index[i];
    const auto file = dir_ / f[1];
    EXPECT_EQ(f[1], SplittingRecorder::part_path("run.csv", i - 1));
    const auto steps = steps_of(file);
    ASSERT_FALSE(steps.empty()) << f[1];
    EXPECT_EQ(steps.front(), next) << "a row lost or twice between parts, at " << f[1];
    EXPECT_EQ(std::to_string(steps.size()), f[2]);
    EXPECT_EQ(std::to_string(steps.front()), f[3]);
    EXPECT_EQ(std::to_string(steps.back()), f[4]);
    EXPECT_EQ(f[6], sample_instant(steps.back(), 1e-4));
    next = steps.back() + 1;
    const auto lines = lines_of(file);
    EXPECT_EQ(lines[0].rfind("step,t,", 0), 0u) << "each part has its header";
    if (i + 1 < index.size()) {
      // Closed after the row that reached the size: less than a row (and the comment) over.
      EXPECT_EQ(lines.back(), "# continued in " + SplittingRecorder::part_path("run.csv", i));
      const std::uint64_t size = std::filesystem::file_size(file) - lines.back().size() - 1;
      EXPECT_GE(size, part);
      EXPECT_LT(size - lines[lines.size() - 2].size() - 1, part);
    } else {
      EXPECT_EQ(lines.back(), "# gaps: none");
    }
  }
  EXPECT_EQ(next, 3000u);
}

TEST_F(Decorators, SplitByDurationInMatFiles) {
  const auto path = dir_ / "run.mat";
  {
    SplitOptions o;
    o.part_duration_s = 0.1;  // 1000 samples a part
    auto rec = make_recorder(path.string(), RecordFormat::kMat, info(), 2, o);
    for (std::uint64_t k = 0; k < 2500; ++k) rec->write(sample(k));
    EXPECT_EQ(rec->rows(), 1250u);
    rec->close();
  }
  const auto index = lines_of(dir_ / "run_index.csv");
  ASSERT_EQ(index.size(), 4u);
  EXPECT_EQ(index[1], "0,run_0000.mat,500,0,998,0.0000,0.0998");
  EXPECT_EQ(index[2], "1,run_0001.mat,500,1000,1998,0.1000,0.1998");
  EXPECT_EQ(index[3], "2,run_0002.mat,250,2000,2498,0.2000,0.2498");
  for (int i = 0; i < 3; ++i)
    EXPECT_GT(std::filesystem::file_size(dir_ / SplittingRecorder::part_path("run.mat", i)), 0u);
}

TEST_F(Decorators, AMat73RecordingsSizeIsItsDataNotThePartKeptAheadOfIt) {
  // An open MAT 7.3 file is longer than its data: after each chunk the recorder extends it
  // past the next chunk set and 1 MiB (docs/formats.md), which --max-size and --split-size
  // must not count. The limit is reached by HDF5's end of allocation, and the closed file
  // (trimmed to it, with the legends and meta) holds at least the limit. Counted by the file's
  // size instead, it stopped near 1 MiB of data with a 3 MiB limit.
  const auto path = dir_ / "run.mat";
  const std::uint64_t max = 3 * 1024 * 1024;
  {
    SplitOptions o;
    o.max_bytes = max;
    auto rec = make_recorder(path.string(), RecordFormat::kMat, info(), 1, o);
    for (std::uint64_t k = 0; k < 100000 && !rec->full(); ++k) rec->write(sample(k));
    EXPECT_TRUE(rec->full());
    rec->close();
  }
  const std::uint64_t size = std::filesystem::file_size(path);
  EXPECT_GE(size, max);
  EXPECT_LT(size, max + 1024 * 1024) << "past the limit by more than a chunk and the meta";
}

TEST_F(Decorators, AnUnwritablePathIsRefusedAtOnce) {
  SplitOptions o;
  o.part_bytes = 1000;
  EXPECT_THROW(
      make_recorder((dir_ / "nowhere" / "run.csv").string(), RecordFormat::kCsv, info(), 1, o),
      std::runtime_error);
}

}  // namespace
}  // namespace suspftc
