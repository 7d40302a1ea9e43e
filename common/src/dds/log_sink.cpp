#include "suspftc/dds/log_sink.hpp"

#include <dds/dds.h>
#include <dds/ddsrt/log.h>

#include <atomic>

namespace suspftc::dds {
namespace {

std::atomic<LogWrite> g_write{nullptr};

void sink(void*, const dds_log_data_t* d) {
  const LogWrite write = g_write.load();
  if (!write || !d->message) return;
  std::string_view text(d->message, d->size);
  while (!text.empty() && (text.back() == '\n' || text.back() == '\r')) text.remove_suffix(1);
  if (!text.empty()) write(text);
}

}  // namespace

void route_cyclone_log(LogWrite write) {
  g_write.store(write);
  dds_set_log_sink(write ? &sink : nullptr, nullptr);
}

}  // namespace suspftc::dds
