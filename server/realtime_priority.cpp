#include "realtime_priority.hpp"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cstdlib>

namespace suspftc {

std::string schedule_transport_threads(int fifo_priority) {
  // Refused (no privilege), Cyclone could not start its threads and the daemon would not join:
  // asked once of this thread first, and without the privilege the transport keeps the default.
  // The thread then gets back the policy it had (a daemon started under chrt keeps it).
  int policy = SCHED_OTHER;
  sched_param before{};
  pthread_getschedparam(pthread_self(), &policy, &before);
  if (const std::string why = set_scheduler(pthread_self(), fifo_priority); !why.empty())
    return why;
  pthread_setschedparam(pthread_self(), policy, &before);
  // One receive thread for every socket (Cyclone 0.10 names only "recv" in its thread
  // settings; the extra unicast thread it starts by default could not be given a priority).
  std::string threads;
  for (const char* name : {"recv", "tev", "dq.builtins", "dq.user"}) {
    threads += fmt::format(
        "<Thread Name=\"{}\"><Scheduling><Class>realtime</Class><Priority>{}</Priority>"
        "</Scheduling></Thread>",
        name, fifo_priority);
  }
  const std::string xml = fmt::format(
      "<CycloneDDS><Domain><Internal><MultipleReceiveThreads>false</MultipleReceiveThreads>"
      "</Internal><Threads>{}</Threads></Domain></CycloneDDS>",
      threads);
  const char* uri = std::getenv("CYCLONEDDS_URI");
  const std::string merged = uri && *uri ? fmt::format("{},{}", uri, xml) : xml;
  ::setenv("CYCLONEDDS_URI", merged.c_str(), 1);
  return {};
}

void FifoScheduling::update(bool realtime, std::thread::native_handle_type loop,
                            std::thread::native_handle_type writer, std::string_view pace_name) {
  const bool want = priority_ > 0 && realtime;
  if (want == active_ || (want && refused_)) return;
  const int writer_priority = want ? std::max(1, priority_ - 1) : 0;
  const std::string loop_err = set_scheduler(loop, want ? priority_ : 0);
  const std::string writer_err = set_scheduler(writer, writer_priority);
  if (!loop_err.empty() || !writer_err.empty()) {
    spdlog::warn(
        "--realtime-priority {}: SCHED_FIFO refused ({}); running at the default priority "
        "(it needs root or CAP_SYS_NICE)",
        priority_, loop_err.empty() ? writer_err : loop_err);
    refused_ = true;
    return;
  }
  active_ = want;
  if (want) {
    spdlog::info("paced loop under SCHED_FIFO priority {}, state writer {}", priority_,
                 writer_priority);
  } else {
    spdlog::info("pace {}: paced loop and state writer back on the default scheduler", pace_name);
  }
}

}  // namespace suspftc
