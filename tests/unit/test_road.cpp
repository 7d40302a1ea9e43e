// Road profiles: the paper's sine (both rear-delay conventions), the bump, and the CSV table.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <complex>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <optional>
#include <regex>
#include <stdexcept>
#include <string>

#include "scenario_errors.hpp"
#include "suspftc/model/parameters.hpp"
#include "suspftc/model/road.hpp"

namespace suspftc {
namespace {

constexpr double kTol = 1e-12;
constexpr int kFr = 0, kFl = 1, kRr = 2, kRl = 3;

double wheelbase() {
  return VehicleParams{}.wheelbase_m();
}

using suspftc::testing::Contains;
using suspftc::testing::reported_line;

TEST(RoadDefaults, WheelbaseIs3_1m) {
  EXPECT_NEAR(wheelbase(), 3.1, 1e-12);
}

// ---------------------------------------------------------------------------------------
// Sine road, eq. (5)

class SineRoadTest : public ::testing::Test {
 protected:
  SineRoad spec(RearDelay delay) const {
    SineRoad s;  // defaults: a = {0.1, 0.05, 0.1, 0.05}, w = 9 rad/s, v = 20 m/s
    s.rear_delay = delay;
    return s;
  }
  const double a_[4] = {0.1, 0.05, 0.1, 0.05};
  const double w_ = 9.0;
  const double tau_ = 3.1 / 20.0;  // L / v
};

TEST_F(SineRoadTest, DefaultsAreThePapers) {
  const SineRoad s;
  EXPECT_EQ(s.amplitude_m, (CornerArray{0.1, 0.05, 0.1, 0.05}));
  EXPECT_EQ(s.frequency_rad_s, 9.0);
  EXPECT_EQ(s.speed_m_s, 20.0);
  EXPECT_EQ(s.rear_delay, RearDelay::kAdvance);
}

TEST_F(SineRoadTest, AdvanceFrontIsSinWtRearIsAdvancedByLOverV) {
  const Road road(spec(RearDelay::kAdvance), wheelbase());
  for (double t : {0.0, 0.01, 0.1, 0.154, 0.155, 0.2, 0.5, 1.234, 3.9}) {
    const Vector4 z = road.height_m(t);
    EXPECT_NEAR(z[kFr], a_[0] * std::sin(w_ * t), kTol) << "t = " << t;
    EXPECT_NEAR(z[kFl], a_[1] * std::sin(w_ * t), kTol) << "t = " << t;
    EXPECT_NEAR(z[kRr], a_[2] * std::sin(w_ * (t + tau_)), kTol) << "t = " << t;
    EXPECT_NEAR(z[kRl], a_[3] * std::sin(w_ * (t + tau_)), kTol) << "t = " << t;
  }
}

TEST_F(SineRoadTest, AdvanceRearStartsAbove0_098m) {
  const Vector4 z = Road(spec(RearDelay::kAdvance), wheelbase()).height_m(0.0);
  EXPECT_EQ(z[kFr], 0.0);
  EXPECT_EQ(z[kFl], 0.0);
  EXPECT_NEAR(z[kRr], 0.1 * std::sin(9.0 * 0.155), kTol);
  EXPECT_NEAR(z[kRr], 0.0984588, 1e-6);
  EXPECT_NEAR(z[kRl], 0.0492294, 1e-6);
}

TEST_F(SineRoadTest, LagRearIsDelayedByLOverV) {
  const Road road(spec(RearDelay::kLag), wheelbase());
  for (double t : {0.155 + 1e-9, 0.16, 0.2, 0.5, 1.234, 3.9}) {
    const Vector4 z = road.height_m(t);
    EXPECT_NEAR(z[kFr], a_[0] * std::sin(w_ * t), kTol) << "t = " << t;
    EXPECT_NEAR(z[kFl], a_[1] * std::sin(w_ * t), kTol) << "t = " << t;
    EXPECT_NEAR(z[kRr], a_[2] * std::sin(w_ * (t - tau_)), kTol) << "t = " << t;
    EXPECT_NEAR(z[kRl], a_[3] * std::sin(w_ * (t - tau_)), kTol) << "t = " << t;
  }
}

TEST_F(SineRoadTest, LagRearIsExactlyZeroBeforeLOverV) {
  const Road road(spec(RearDelay::kLag), wheelbase());
  for (double t : {0.0, 1e-6, 0.05, 0.1, 0.15, 0.154999}) {
    const Vector4 z = road.height_m(t);
    EXPECT_EQ(z[kRr], 0.0) << "t = " << t;
    EXPECT_EQ(z[kRl], 0.0) << "t = " << t;
    EXPECT_NEAR(z[kFr], a_[0] * std::sin(w_ * t), kTol) << "t = " << t;  // the front already moves
  }
  EXPECT_GT(road.height_m(0.05)[kFr], 0.0);
}

TEST_F(SineRoadTest, LagRearRepeatsTheFrontLOverVLater) {
  const Road road(spec(RearDelay::kLag), wheelbase());
  for (double t : {0.3, 0.77, 2.0}) {
    EXPECT_NEAR(road.height_m(t + tau_)[kRr], road.height_m(t)[kFr], 1e-12) << "t = " << t;
    EXPECT_NEAR(road.height_m(t + tau_)[kRl], road.height_m(t)[kFl], 1e-12) << "t = " << t;
  }
}

TEST_F(SineRoadTest, DelayScalesWithWheelbaseAndSpeed) {
  SineRoad s = spec(RearDelay::kAdvance);
  s.speed_m_s = 10.0;
  s.frequency_rad_s = 2.0;
  s.amplitude_m = {0.01, 0.02, 0.03, 0.04};
  const Road road(s, 2.0);  // tau = 0.2 s
  const Vector4 z = road.height_m(0.7);
  EXPECT_NEAR(z[kFr], 0.01 * std::sin(2.0 * 0.7), kTol);
  EXPECT_NEAR(z[kFl], 0.02 * std::sin(2.0 * 0.7), kTol);
  EXPECT_NEAR(z[kRr], 0.03 * std::sin(2.0 * 0.9), kTol);
  EXPECT_NEAR(z[kRl], 0.04 * std::sin(2.0 * 0.9), kTol);
}

TEST_F(SineRoadTest, NonPositiveSpeedIsRejected) {
  for (double v : {0.0, -20.0, std::nan("")}) {
    SineRoad s;
    s.speed_m_s = v;
    EXPECT_THROW(Road(s, wheelbase()), std::invalid_argument) << "v = " << v;
  }
}

// ---------------------------------------------------------------------------------------
// Bump road

BumpRoad bump(BumpRoad::Shape shape) {
  BumpRoad b;
  b.shape = shape;
  b.height_m = {0.01, 0.02, 0.03, 0.04};
  b.start_s = 0.5;
  b.length_m = 2.0;
  b.speed_m_s = 20.0;  // the bump lasts 0.1 s under a wheel; rear edge at 0.5 + 0.155
  return b;
}

TEST(BumpRoadTest, StepIsZeroBeforeTheEdgeAndHeightAfter) {
  const Road road(bump(BumpRoad::Shape::kStep), wheelbase());
  const double rear_edge = 0.5 + wheelbase() / 20.0;
  for (double t : {0.0, 0.2, 0.4999}) EXPECT_EQ(road.height_m(t), Vector4::Zero()) << "t = " << t;
  for (double t : {0.5, 0.5001, 0.6, rear_edge - 1e-6}) {
    const Vector4 z = road.height_m(t);
    EXPECT_DOUBLE_EQ(z[kFr], 0.01) << "t = " << t;
    EXPECT_DOUBLE_EQ(z[kFl], 0.02) << "t = " << t;
    EXPECT_EQ(z[kRr], 0.0) << "t = " << t;
    EXPECT_EQ(z[kRl], 0.0) << "t = " << t;
  }
  for (double t : {rear_edge + 1e-9, 0.7, 1.0, 10.0}) {  // a step is held: every wheel is up
    const Vector4 z = road.height_m(t);
    EXPECT_DOUBLE_EQ(z[kFr], 0.01) << "t = " << t;
    EXPECT_DOUBLE_EQ(z[kFl], 0.02) << "t = " << t;
    EXPECT_DOUBLE_EQ(z[kRr], 0.03) << "t = " << t;
    EXPECT_DOUBLE_EQ(z[kRl], 0.04) << "t = " << t;
  }
}

TEST(BumpRoadTest, CosineIsZeroBeforeStart) {
  const Road road(bump(BumpRoad::Shape::kCosine), wheelbase());
  for (double t : {0.0, 0.3, 0.4999999})
    EXPECT_EQ(road.height_m(t), Vector4::Zero()) << "t = " << t;
  EXPECT_EQ(road.height_m(0.5), Vector4::Zero());  // 1 - cos(0) = 0 at the edge itself
}

TEST(BumpRoadTest, CosinePeaksAtHalfLength) {
  const Road road(bump(BumpRoad::Shape::kCosine), wheelbase());
  const double tau = wheelbase() / 20.0;
  const double front_peak = 0.5 + 1.0 / 20.0;  // half of 2 m at 20 m/s
  const Vector4 zf = road.height_m(front_peak);
  EXPECT_NEAR(zf[kFr], 0.01, kTol);
  EXPECT_NEAR(zf[kFl], 0.02, kTol);
  EXPECT_EQ(zf[kRr], 0.0);
  EXPECT_EQ(zf[kRl], 0.0);
  const Vector4 zr = road.height_m(front_peak + tau);
  EXPECT_NEAR(zr[kRr], 0.03, kTol);
  EXPECT_NEAR(zr[kRl], 0.04, kTol);
  EXPECT_EQ(zr[kFr], 0.0);  // the front is past its bump by then
  EXPECT_EQ(zr[kFl], 0.0);
  // Nowhere higher than the peak.
  for (double t = 0.0; t < 1.0; t += 1e-3) {
    const Vector4 z = road.height_m(t);
    EXPECT_LE(z[kFr], 0.01 + kTol);
    EXPECT_LE(z[kRl], 0.04 + kTol);
    EXPECT_GE(z.minCoeff(), 0.0);
  }
}

TEST(BumpRoadTest, CosineShapeIsHalfOneMinusCos) {
  const Road road(bump(BumpRoad::Shape::kCosine), wheelbase());
  const double tau = wheelbase() / 20.0;
  for (double s : {0.1, 0.25, 0.4, 0.75, 0.9}) {  // fraction of the bump length
    const double t = 0.5 + s * 0.1;
    const double shape = 0.5 * (1.0 - std::cos(2.0 * std::numbers::pi * s));
    EXPECT_NEAR(road.height_m(t)[kFr], 0.01 * shape, kTol) << "s = " << s;
    EXPECT_NEAR(road.height_m(t + tau)[kRl], 0.04 * shape, kTol) << "s = " << s;
  }
  EXPECT_NEAR(road.height_m(0.525)[kFl], 0.5 * 0.02, kTol);  // a quarter in: half height
}

TEST(BumpRoadTest, CosineIsBackToZeroAfterTheBump) {
  const Road road(bump(BumpRoad::Shape::kCosine), wheelbase());
  const double tau = wheelbase() / 20.0;
  for (double t : {0.6 + 1e-9, 0.61, 0.65}) {
    EXPECT_EQ(road.height_m(t)[kFr], 0.0) << "t = " << t;
    EXPECT_EQ(road.height_m(t)[kFl], 0.0) << "t = " << t;
  }
  for (double t : {0.6 + tau + 1e-9, 0.8, 1.0, 4.0, 100.0}) {
    EXPECT_EQ(road.height_m(t), Vector4::Zero()) << "t = " << t;
  }
  EXPECT_NEAR(road.height_m(0.6)[kFr], 0.0, kTol);  // continuous at the end
}

TEST(BumpRoadTest, BadSpeedOrLengthIsRejected) {
  BumpRoad b = bump(BumpRoad::Shape::kCosine);
  b.speed_m_s = 0.0;
  EXPECT_THROW(Road(b, wheelbase()), std::invalid_argument);
  b = bump(BumpRoad::Shape::kCosine);
  b.length_m = 0.0;
  EXPECT_THROW(Road(b, wheelbase()), std::invalid_argument);
  b.shape = BumpRoad::Shape::kStep;  // a step has no length
  EXPECT_NO_THROW(Road(b, wheelbase()));
}

// ---------------------------------------------------------------------------------------
// Table road from a CSV file

class TableRoadTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = std::filesystem::temp_directory_path() /
           ("suspftc_road_" + std::string(info->name()) + "_" + std::to_string(::getpid()));
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override {
    std::error_code ec;
    std::filesystem::remove_all(dir_, ec);
  }
  std::string write(const std::string& name, const std::string& text) const {
    const auto p = dir_ / name;
    std::ofstream(p) << text;
    return p.string();
  }
  // The message load_road_table throws for `text`; a failure if it does not throw.
  std::string error_of(const std::string& text, std::string* path_out = nullptr) const {
    const std::string path = write("bad.csv", text);
    if (path_out) *path_out = path;
    try {
      load_road_table(path);
    } catch (const std::runtime_error& e) {
      return e.what();
    }
    ADD_FAILURE() << "expected a std::runtime_error for:\n" << text;
    return {};
  }
  std::filesystem::path dir_;
};

// A bad line is quoted as a short escaped excerpt, never whole: a 1 MB line (the limit: 40
// bytes, escaped, then "..."), and a line with control characters stays one line.
TEST_F(TableRoadTest, ABadLineIsQuotedAsAShortEscapedExcerpt) {
  std::string path;
  const std::string huge =
      error_of("t,fr,fl,rr,rl\n0,0,0,0,0\n" + std::string(1 << 20, 'x') + "\n", &path);
  EXPECT_NE(huge.find("line 3: expected 5 numbers"), std::string::npos) << huge.substr(0, 300);
  EXPECT_NE(huge.find("got '" + std::string(40, 'x') + "...'"), std::string::npos)
      << huge.substr(0, 300);
  EXPECT_LE(huge.size(), path.size() + 120 + 40 + 3);
  const std::string forged = error_of("t,fr,fl,rr,rl\n0,0,0,0,0\nevil\r<0>fake\x1b[2J\n");
  EXPECT_EQ(forged.find('\r'), std::string::npos) << forged;
  EXPECT_EQ(forged.find('\x1b'), std::string::npos) << forged;
  EXPECT_NE(forged.find("got 'evil\\r<0>fake\\x1b[2J'"), std::string::npos) << forged;
}

TEST_F(TableRoadTest, ReadsRowsWithAHeader) {
  const TableRoad t = load_road_table(write("road.csv",
                                            "t,fr,fl,rr,rl\n"
                                            "0.0,0,0,0,0\n"
                                            "1.0,0.1,0.2,0.3,0.4\n"
                                            "3.0,0.3,0.0,-0.1,0.4\n"));
  ASSERT_EQ(t.time_s.size(), 3u);
  ASSERT_EQ(t.height_m.size(), 3u);
  EXPECT_EQ(t.time_s[0], 0.0);
  EXPECT_EQ(t.time_s[2], 3.0);
  EXPECT_EQ(t.height_m[1], Vector4(0.1, 0.2, 0.3, 0.4));
  EXPECT_EQ(t.height_m[2], Vector4(0.3, 0.0, -0.1, 0.4));
}

TEST_F(TableRoadTest, HeaderIsOptionalAndCommentsAndBlankLinesAreSkipped) {
  const TableRoad t = load_road_table(write("road.csv",
                                            "0,0,0,0,0\n"
                                            "# a comment\n"
                                            "\n"
                                            "0.5, 1, 2, 3, 4\n"));
  ASSERT_EQ(t.time_s.size(), 2u);
  EXPECT_EQ(t.time_s[1], 0.5);
  EXPECT_EQ(t.height_m[1], Vector4(1, 2, 3, 4));
}

TEST_F(TableRoadTest, InterpolatesLinearlyAndHoldsTheEnds) {
  const Road road(load_road_table(write("road.csv",
                                        "t,fr,fl,rr,rl\n"
                                        "1.0,0,0,0,0\n"
                                        "2.0,0.1,0.2,0.3,0.4\n"
                                        "4.0,0.3,0.0,-0.1,0.4\n")),
                  wheelbase());
  auto expect_near = [](const Vector4& a, const Vector4& e, double t) {
    for (int i = 0; i < 4; ++i) EXPECT_NEAR(a[i], e[i], kTol) << "t = " << t << ", corner " << i;
  };
  expect_near(road.height_m(1.5), Vector4(0.05, 0.1, 0.15, 0.2), 1.5);
  expect_near(road.height_m(1.25), Vector4(0.025, 0.05, 0.075, 0.1), 1.25);
  expect_near(road.height_m(2.0), Vector4(0.1, 0.2, 0.3, 0.4), 2.0);  // a knot
  expect_near(road.height_m(3.0), Vector4(0.2, 0.1, 0.1, 0.4), 3.0);
  expect_near(road.height_m(3.5), Vector4(0.25, 0.05, 0.0, 0.4), 3.5);
  // Held at the ends; no rear delay is added to a table.
  expect_near(road.height_m(0.0), Vector4::Zero(), 0.0);
  expect_near(road.height_m(-5.0), Vector4::Zero(), -5.0);
  expect_near(road.height_m(4.0), Vector4(0.3, 0.0, -0.1, 0.4), 4.0);
  expect_near(road.height_m(100.0), Vector4(0.3, 0.0, -0.1, 0.4), 100.0);
}

TEST_F(TableRoadTest, SingleSampleIsHeldEverywhere) {
  const Road road(load_road_table(write("one.csv", "0.5,1,2,3,4\n")), wheelbase());
  for (double t : {0.0, 0.5, 7.0}) EXPECT_EQ(road.height_m(t), Vector4(1, 2, 3, 4)) << "t = " << t;
}

TEST_F(TableRoadTest, RepeatedTimeNamesFileAndLine) {
  std::string path;
  const std::string msg = error_of(
      "t,fr,fl,rr,rl\n"
      "0,0,0,0,0\n"
      "1,0,0,0,0\n"
      "1,0.1,0,0,0\n",
      &path);
  EXPECT_TRUE(Contains(msg, path));
  EXPECT_EQ(reported_line(msg), 4) << msg;
}

TEST_F(TableRoadTest, DecreasingTimeNamesFileAndLine) {
  std::string path;
  const std::string msg = error_of(
      "t,fr,fl,rr,rl\n"
      "0,0,0,0,0\n"
      "# comment lines count\n"
      "1,0,0,0,0\n"
      "0.5,0,0,0,0\n",
      &path);
  EXPECT_TRUE(Contains(msg, path));
  EXPECT_EQ(reported_line(msg), 5) << msg;
}

TEST_F(TableRoadTest, MalformedRowNamesFileAndLine) {
  for (const char* row : {"2,0.1,abc,0,0", "2,0.1,0.2", "2;0.1;0.2;0.3;0.4", "fr,fl"}) {
    std::string path;
    const std::string msg =
        error_of(std::string("t,fr,fl,rr,rl\n0,0,0,0,0\n1,0,0,0,0\n") + row + "\n", &path);
    EXPECT_TRUE(Contains(msg, path)) << "row '" << row << "'";
    EXPECT_EQ(reported_line(msg), 4) << "row '" << row << "'";
  }
}

// A row with more than five values, or trailing junk, is not a "t,fr,fl,rr,rl" row either.
TEST_F(TableRoadTest, RowWithExtraValuesIsMalformed) {
  for (const char* row : {"2,0.1,0.2,0.3,0.4,0.5", "2,0.1,0.2,0.3,0.4x"}) {
    std::string path;
    const std::string msg = error_of(std::string("t,fr,fl,rr,rl\n0,0,0,0,0\n") + row + "\n", &path);
    EXPECT_TRUE(Contains(msg, path)) << "row '" << row << "'";
    EXPECT_EQ(reported_line(msg), 3) << "row '" << row << "'";
  }
}

TEST_F(TableRoadTest, NonFiniteValueNamesFileAndLine) {
  std::string path;
  const std::string msg = error_of("0,0,0,0,0\n1,inf,0,0,0\n", &path);
  EXPECT_TRUE(Contains(msg, path));
  EXPECT_EQ(reported_line(msg), 2) << msg;
}

TEST_F(TableRoadTest, EmptyOrHeaderOnlyFileIsAnError) {
  std::string path;
  EXPECT_TRUE(Contains(error_of("", &path), path));
  EXPECT_TRUE(Contains(error_of("t,fr,fl,rr,rl\n", &path), path));
}

TEST_F(TableRoadTest, MissingFileIsAnErrorNamingIt) {
  const std::string path = (dir_ / "nowhere.csv").string();
  try {
    load_road_table(path);
    FAIL() << "expected a std::runtime_error";
  } catch (const std::runtime_error& e) {
    EXPECT_TRUE(Contains(e.what(), path));
  }
}

TEST_F(TableRoadTest, EmptyTableIsRejectedByTheRoad) {
  EXPECT_THROW(Road(TableRoad{}, wheelbase()), std::invalid_argument);
}

// ---------------------------------------------------------------------------------------
// ISO 8608 random road

class RandomRoadTest : public ::testing::Test {
 protected:
  static RandomRoad spec(IsoRoadClass c = IsoRoadClass::kC, std::uint64_t seed = 1) {
    RandomRoad r;
    r.road_class = c;
    r.seed = seed;
    r.length_m = 2048.0;  // 81 920 samples: quick, and 22 band bins below 0.022 cycle/m
    return r;
  }
  static double mean_square(const std::vector<double>& z) {
    double s = 0.0;
    for (double v : z) s += v * v;
    return s / static_cast<double>(z.size());
  }
  static double mean(const std::vector<double>& z) {
    double s = 0.0;
    for (double v : z) s += v;
    return s / static_cast<double>(z.size());
  }
  // G_d(n) of the spec's class.
  static double psd(const RandomRoad& r, double n) {
    return iso8608_reference_psd_m3(r.road_class) * std::pow(n / 0.1, -2.0);
  }
};

TEST_F(RandomRoadTest, ClassesAreTheStandardsGeometricMeans) {
  // ISO 8608 Table: G_d(n0) = 16, 64, 256, ... 262 144 x 1e-6 m^3 for A to H.
  const double expected[8] = {16e-6,   64e-6,    256e-6,   1024e-6,
                              4096e-6, 16384e-6, 65536e-6, 262144e-6};
  for (int c = 0; c < 8; ++c) {
    EXPECT_NEAR(iso8608_reference_psd_m3(static_cast<IsoRoadClass>(c)), expected[c],
                1e-12 * expected[c])
        << "class "
        << "ABCDEFGH"[c];
  }
}

// Each Fourier coefficient of the synthesised profile, computed here by direct summation (not
// by the FFT that made it), has the amplitude sqrt(2 G_d(n_k) dn) inside the band and none
// outside: the spectrum is ISO 8608's, whatever the FFT's conventions.
TEST_F(RandomRoadTest, FourierCoefficientsAreTheSpectrumsAmplitudes) {
  const RandomRoad r = spec();
  const auto p = iso8608_profile(r);
  const std::size_t n = p->right_m.size();
  ASSERT_EQ(n, 81920u);
  const double length_m = static_cast<double>(n) * r.spacing_m;
  const double dn = 1.0 / length_m;
  for (std::size_t k : {10u, 22u, 23u, 100u, 1000u, 5000u, 5796u, 5797u, 6000u, 20000u}) {
    std::complex<double> c = 0.0;
    for (std::size_t j = 0; j < n; ++j) {
      c +=
          p->right_m[j] * std::polar(1.0, -2.0 * std::numbers::pi * static_cast<double>(k * j % n) /
                                              static_cast<double>(n));
    }
    const double amplitude_m = 2.0 * std::abs(c) / static_cast<double>(n);
    const double nk = static_cast<double>(k) * dn;
    const bool in_band = nk >= r.min_wavenumber_cycle_m && nk <= r.max_wavenumber_cycle_m;
    const double expected_m = in_band ? std::sqrt(2.0 * psd(r, nk) * dn) : 0.0;
    EXPECT_NEAR(amplitude_m, expected_m, 1e-9 * std::sqrt(2.0 * psd(r, 0.011) * dn))
        << "k = " << k << ", n = " << nk << " cycle/m, in band: " << in_band;
  }
}

// The profile's mean square is the spectrum's integral over the band, G_d(n0) n0^2 (1/n1 -
// 1/n2), to the discretisation of the sum (dn / (2 n1) = 2 %): the height is right in metres.
TEST_F(RandomRoadTest, MeanSquareIsTheIntegralOfTheSpectrum) {
  RandomRoad r = spec();
  r.length_m = 13107.2;  // the default period: dn / (2 n1) = 0.35 %
  const auto p = iso8608_profile(r);
  const double n0 = 0.1, n1 = r.min_wavenumber_cycle_m, n2 = r.max_wavenumber_cycle_m;
  const double integral_m2 = iso8608_reference_psd_m3(r.road_class) * n0 * n0 * (1 / n1 - 1 / n2);
  EXPECT_NEAR(mean_square(p->right_m), integral_m2, 0.01 * integral_m2);
  EXPECT_NEAR(mean_square(p->left_m), integral_m2, 0.01 * integral_m2);
  EXPECT_NEAR(mean(p->right_m), 0.0, 1e-12);
  // Class C over ISO's band: sqrt(256e-6 * 0.01 * (1/0.011 - 1/2.83)) = 15.2 mm RMS.
  EXPECT_NEAR(std::sqrt(mean_square(p->right_m)), 15.2e-3, 0.2e-3);
}

TEST_F(RandomRoadTest, EachClassIsTwiceTheHeightOfTheOneBefore) {
  const auto a = iso8608_profile(spec(IsoRoadClass::kA, 5));
  const auto b = iso8608_profile(spec(IsoRoadClass::kB, 5));
  for (std::size_t j = 0; j < a->right_m.size(); j += 997) {
    EXPECT_NEAR(b->right_m[j], 2.0 * a->right_m[j], 1e-15) << j;
  }
}

// z_left = rho z_right + sqrt(1 - rho^2) z_other, z_other with the same spectrum: the part of
// the left track that the right one does not explain has exactly (1 - rho^2) of its variance.
TEST_F(RandomRoadTest, LeftTrackCorrelatesWithTheRightByRho) {
  for (double rho : {0.0, 0.5, 0.9, -0.3}) {
    RandomRoad r = spec();
    r.left_right_correlation = rho;
    const auto p = iso8608_profile(r);
    std::vector<double> rest(p->left_m.size());
    for (std::size_t j = 0; j < rest.size(); ++j) rest[j] = p->left_m[j] - rho * p->right_m[j];
    const double var = mean_square(p->right_m);
    EXPECT_NEAR(mean_square(rest), (1 - rho * rho) * var, 1e-9 * var) << "rho " << rho;
    double cov = 0.0;
    for (std::size_t j = 0; j < rest.size(); ++j) cov += p->left_m[j] * p->right_m[j];
    cov /= static_cast<double>(rest.size());
    const double corr = cov / std::sqrt(var * mean_square(p->left_m));
    EXPECT_NEAR(corr, rho, 0.25) << "rho " << rho;  // one 2 km sample of a red spectrum
  }
  RandomRoad same = spec();
  same.left_right_correlation = 1.0;
  const auto p = iso8608_profile(same);
  EXPECT_EQ(p->left_m, p->right_m);
}

TEST_F(RandomRoadTest, RearWheelsMeetTheFrontWheelsRoadAWheelbaseLater) {
  const RandomRoad r = spec();
  const Road road(r, wheelbase());
  const double lag_s = wheelbase() / r.speed_m_s;
  for (double t : {0.2, 0.5, 1.234, 7.77, 60.0}) {
    const Vector4 now = road.height_m(t);
    const Vector4 before = road.height_m(t - lag_s);
    EXPECT_NEAR(now[kRr], before[kFr], 1e-12) << "t = " << t;
    EXPECT_NEAR(now[kRl], before[kFl], 1e-12) << "t = " << t;
    EXPECT_NE(now[kFr], now[kFl]);
  }
}

// At a sample the interpolation is the sample; between samples it is smooth; after one
// period the road repeats.
TEST_F(RandomRoadTest, HeightInterpolatesTheSamplesAndRepeatsAfterThePeriod) {
  const RandomRoad r = spec();
  const Road road(r, wheelbase());
  const auto p = iso8608_profile(r);
  for (std::size_t j : {0u, 1u, 17u, 40000u, 81919u}) {
    const double t = static_cast<double>(j) * r.spacing_m / r.speed_m_s;
    EXPECT_NEAR(road.height_m(t)[kRr], p->right_m[j], 1e-12) << j;
    EXPECT_NEAR(road.height_m(t)[kRl], p->left_m[j], 1e-12) << j;
  }
  const double period_s = r.length_m / r.speed_m_s;
  for (double t : {0.3, 5.0}) {
    EXPECT_NEAR(road.height_m(t + period_s)[kFr], road.height_m(t)[kFr], 1e-9);
  }
  // A 1 us step (20 um of road) changes the height by at most the slope times 20 um.
  double worst_m = 0.0;
  for (double t = 0.0; t < 1.0; t += 1e-4) {
    worst_m = std::max(worst_m, std::abs(road.height_m(t + 1e-6)[kFr] - road.height_m(t)[kFr]));
  }
  EXPECT_LT(worst_m, 2e-5);
}

TEST_F(RandomRoadTest, TheSeedMakesTheRoad) {
  const auto a = iso8608_profile(spec(IsoRoadClass::kC, 1));
  const auto a_again = iso8608_profile(spec(IsoRoadClass::kC, 1));
  EXPECT_EQ(a.get(), a_again.get()) << "one spec, one shared profile";
  RandomRoad other = spec(IsoRoadClass::kC, 1);
  other.left_right_correlation = 0.2;
  EXPECT_EQ(iso8608_profile(other)->right_m, a->right_m) << "rho changes only the left track";
  const auto b = iso8608_profile(spec(IsoRoadClass::kC, 2));
  EXPECT_NE(a->right_m, b->right_m);
  EXPECT_NE(a->right_m, a->left_m);
}

TEST_F(RandomRoadTest, BadSpecsAreRefusedNamingTheField) {
  auto message = [](RandomRoad r) {
    try {
      iso8608_profile(r);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  RandomRoad r = spec();
  r.spacing_m = 0.2;
  EXPECT_TRUE(Contains(message(r), "road.spacing_m = 0.2")) << message(r);
  r = spec();
  r.left_right_correlation = 1.5;
  EXPECT_TRUE(Contains(message(r), "road.left_right_correlation")) << message(r);
  r = spec();
  r.min_wavenumber_cycle_m = 1e-4;
  EXPECT_TRUE(Contains(message(r), "road.min_wavenumber_cycle_m")) << message(r);
  r = spec();
  r.speed_m_s = 0.0;
  EXPECT_TRUE(Contains(message(r), "road.speed_m_s")) << message(r);
  r = spec();
  r.length_m = 1e9;
  EXPECT_TRUE(Contains(message(r), "road.length_m")) << message(r);
}

}  // namespace
}  // namespace suspftc
