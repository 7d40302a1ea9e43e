#pragma once
// A recorder into memory, for run() and Client.record(): behind a DecimatingRecorder, as
// suspd's recorders are.
#include <algorithm>
#include <array>
#include <string>
#include <vector>

#include "core.hpp"
#include "suspftc/io/recorder.hpp"
#include "suspftc/io/sample_columns.hpp"

namespace suspftc::python {

// A recorder into memory: the columns of record_columns(), numbers as arrays of doubles,
// texts as codes into a legend (the texts change rarely). Behind a DecimatingRecorder, as
// suspd's recorders are.
class ArrayRecorder final : public Recorder {
 public:
  // `rows`: the rows expected, reserved up to a bound (a long run's columns grow as they go:
  // nothing is claimed up front for rows that a Ctrl-C or a failure never brings).
  ArrayRecorder(double sample_period_s, std::size_t expected) : instant_(sample_period_s) {
    const std::size_t rows = std::min<std::size_t>(expected, std::size_t{1} << 20);
    std::size_t numeric = 0;
    for (const auto& c : record_columns()) numeric += c.unit == "-" ? 0 : 1;
    numbers_.resize(numeric - 1);  // t is kept apart
    for (auto& c : numbers_) c.reserve(rows);
    steps_.reserve(rows);
    t_.reserve(rows);
    for (auto& c : codes_) c.reserve(rows);
  }

  void write(const Sample& s) override {
    struct Out {
      ArrayRecorder& r;
      const Sample& s;
      std::size_t j = 0;
      void step(std::uint64_t k) { r.steps_.push_back(k); }
      void time(const Sample& x) { r.t_.push_back(r.instant_(x.step)); }
      void number(double v) { r.numbers_[j++].push_back(v); }
      void text(TextColumn c) {
        const auto i = static_cast<std::size_t>(c);
        if (r.rows_ == 0 || column_text_changed(r.last_, s, c)) {
          const std::string t = column_text(s, c);
          auto& legend = r.legends_[i];
          const auto at = std::find(legend.begin(), legend.end(), t);
          r.code_[i] = static_cast<std::int32_t>(at - legend.begin());
          if (at == legend.end()) legend.push_back(t);
        }
        r.codes_[i].push_back(r.code_[i]);
      }
    } out{*this, s};
    for_each_column(s, out);
    // What the text columns are computed from, for the next row's change test.
    last_.mode = s.mode;
    last_.faults = s.faults;
    last_.actuator_faults = s.actuator_faults;
    last_.ftc = s.ftc;
    last_.saturated_sensors = s.saturated_sensors;
    last_.fdi.alarms = s.fdi.alarms;
    last_.fdi.isolated = s.fdi.isolated;
    ++rows_;
  }
  void comment(std::string_view) override {}
  void flush() override {}
  void close() override {}
  std::uint64_t rows() const override { return rows_; }
  const std::string& path() const override { return path_; }

  // The columns by name: numbers as float64 arrays (step as uint64), texts as (codes, legend).
  py::dict take() {
    py::dict numbers, texts;
    std::size_t j = 0, c = 0;
    for (const auto& col : record_columns()) {
      if (col.name == "step") {
        numbers["step"] = to_array(std::move(steps_));
      } else if (col.name == "t") {
        numbers["t"] = to_array(std::move(t_));
      } else if (col.unit == "-") {
        texts[col.name.c_str()] = py::make_tuple(to_array(std::move(codes_[c])), legends_[c]);
        ++c;
      } else {
        numbers[col.name.c_str()] = to_array(std::move(numbers_[j++]));
      }
    }
    py::dict d;
    d["numbers"] = numbers;
    d["texts"] = texts;
    return d;
  }

 private:
  Instants instant_;
  std::string path_ = "<memory>";
  std::uint64_t rows_ = 0;
  std::vector<std::uint64_t> steps_;
  std::vector<double> t_;
  std::vector<std::vector<double>> numbers_;
  std::array<std::vector<std::int32_t>, kNumTextColumns> codes_;
  std::array<std::vector<std::string>, kNumTextColumns> legends_;
  std::array<std::int32_t, kNumTextColumns> code_{};
  Sample last_;
};

}  // namespace suspftc::python
