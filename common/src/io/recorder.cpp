#include "suspftc/io/recorder.hpp"

#include <fmt/format.h>

#include <stdexcept>

#include "suspftc/io/csv_recorder.hpp"
#include "suspftc/io/mat_recorder.hpp"
#include "suspftc/util/names.hpp"

namespace suspftc {

std::string_view to_string(RecordFormat format) {
  return name_of(format, kRecordFormatNames);
}

std::optional<RecordFormat> record_format_from_string(std::string_view name) {
  return from_name<RecordFormat>(name, kRecordFormatNames);
}

RecordFormat record_format_for(const std::string& path,
                               const std::optional<std::string>& requested) {
  const bool mat_name = path.size() > 4 && path.ends_with(".mat");
  if (!requested) return mat_name ? RecordFormat::kMat : RecordFormat::kCsv;
  const auto format = record_format_from_string(*requested);
  if (!format) {
    throw std::invalid_argument("--format: " +
                                not_one_of(*requested, "a record format", kRecordFormatNames));
  }
  if (*format == RecordFormat::kCsv && mat_name) {
    throw std::invalid_argument(fmt::format(
        "--format csv: the file {} is named .mat; expected a CSV name or --format mat", path));
  }
  return *format;
}

std::unique_ptr<Recorder> make_recorder(const std::string& path, RecordFormat format,
                                        const RecordingInfo& info) {
  if (format == RecordFormat::kMat) return std::make_unique<MatRecorder>(path, info);
  return std::make_unique<CsvRecorder>(path);
}

}  // namespace suspftc
