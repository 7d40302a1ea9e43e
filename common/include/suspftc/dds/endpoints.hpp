#pragma once
// Typed topics, writers and readers over the generated C types, and the QoS of each topic.
//
// QoS plan (docs: docs/dds-topics.md):
//   state        writer reliable keep-last `depth` (the server uses 5000, 0.5 s at 10 kHz: a
//                reader that died unseen never blocks the stream, as keep-all would until
//                its lease expired; a live reader > depth behind loses the oldest); readers
//                reliable keep-last `depth` (recorders, lockstep) or best-effort keep-last 1
//                (dashboards); volatile
//   actuator     reliable, keep-last 1, volatile (stale answers dropped by step); automatic
//                liveliness, lease kControllerLease (a controller whose process dies is seen
//                gone within it: the server's watchdog trips at once); deadline
//                kControllerDeadline (the rate a driving controller promises). A writer must
//                offer both no longer than the reader requests, or the two never match
//   fault, control  reliable, keep-all bounded by resource limits, volatile
//   ack          reliable, keep-last 64, transient-local (an ack is not lost when the client's
//                reader matched late; transport acks prove delivery only, this topic is the
//                application's answer)
//   event        reliable, keep-last 256, volatile
//   status       reliable, keep-last 1, transient-local (late joiners see it at once);
//                automatic liveliness, lease kServerLease: a server that dies (SIGKILL, a
//                crash: no dispose) is seen gone within it instead of the participant's
//                10 s lease; this matters for a paused server, whose status is all it sends
#include <atomic>
#include <chrono>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "suspftc/dds/entity.hpp"
#include "suspftc/dds/security.hpp"

namespace suspftc::dds {

enum class TopicKind { kState, kStateBestEffort, kActuator, kCommand, kAck, kEvent, kStatus };

// The status writer's liveliness lease: how long after a server dies its readers see its
// status instance NOT_ALIVE. Cyclone asserts it for the participant, so a busy server does
// not lose it; 1 s is 10 status periods.
constexpr std::chrono::milliseconds kServerLease{1000};

// An external controller's actuator writer offers automatic liveliness with a lease of its
// choosing (default kControllerLease) and the deadline kControllerDeadline; the server's
// reader requests a lease of at most kMaxControllerLease and the same deadline. A writer that
// offers a longer lease or deadline (or none) never matches, and the client says why
// (incompatible_qos_text). The offered lease is the one the reader's side enforces: Cyclone
// renews it with every message from the controller's participant (answers, heartbeats,
// acknowledgements) and asserts it every 80 % of the lease when there are none (a paused
// vehicle). A live controller whose whole process is starved for the lease loses it all the
// same, and then the vehicle: 100 ms did so once, and 250 ms once in a lockstep test, on this
// 2-core machine at load 7-9 (builds and a fuzz run beside it). 250 ms finds a dead controller
// 4 times sooner than the default 1 s --controller-timeout; a controller on a machine that
// stalls for longer offers more (susp control --lease). In realtime the count of publish
// periods trips long before either.
constexpr std::chrono::milliseconds kControllerLease{250};
constexpr std::chrono::milliseconds kMaxControllerLease{10000};
// The deadline is the promise, not the trigger: a paused or stepped vehicle sends no state, so
// a healthy controller misses any wall-clock deadline then. The server trips on silence
// counted in simulation time (and on a lost liveliness), never on this.
constexpr std::chrono::milliseconds kControllerDeadline{1000};
// The actuator writer's liveliness: kActuator's QoS with this lease instead.
void set_controller_lease(dds_qos_t* qos, std::chrono::milliseconds lease);
// A reader that ignores its own participant's writers (a server's reader of the status
// topic: it looks for other servers of its vehicle, not at itself). The duration is unused.
void ignore_own_participant(dds_qos_t* qos, std::chrono::milliseconds);

// Fills qos for a topic kind; `depth` is the keep-last depth of state readers/writers.
void apply_qos(dds_qos_t* qos, TopicKind kind, int depth = 1000);

// One topic: its name, its generated type and the kind of its QoS. The table of every topic
// is in dds/messages.hpp (the only header that sees the generated types).
struct TopicSpec {
  const char* name;
  const dds_topic_descriptor_t* descriptor;
  TopicKind kind;
};

// A DDS return code as text ("Timeout"), for logs.
std::string return_code_text(dds_return_t rc);

// A process joins a domain one way: as one identity of one PKI folder, or without security.
// Cyclone 0.10.2's access control plugin gives every later participant of a domain in a
// process the permissions of the first secure one (ACCESS_CONTROL_USE_ONE_PERMISSION in its
// access_control.c: a viewer and an operator in one test process both got the viewer's), and
// a process that had a plain and a secure participant on one domain crashed here. A
// participant that would do otherwise throws SecurityError saying how the process joined.
class JoinToken {
 public:
  JoinToken() = default;
  JoinToken(dds_domainid_t domain, std::string key, std::string description);
  ~JoinToken();
  JoinToken(JoinToken&& o) noexcept;
  JoinToken& operator=(JoinToken&& o) noexcept;
  JoinToken(const JoinToken&) = delete;
  JoinToken& operator=(const JoinToken&) = delete;

 private:
  void release();
  dds_domainid_t domain_ = 0;
  bool active_ = false;
};

class Participant {
 public:
  explicit Participant(dds_domainid_t domain);
  // With security enabled: its files are checked first (SecurityError names a bad one), then
  // the participant is made with the security properties, which Cyclone checks again (the
  // certificate chain, the permissions' grant and validity): a failure throws SecurityError.
  Participant(dds_domainid_t domain, const SecurityOptions& security);
  // With explicit QoS properties (the tests' attackers: any file, any combination).
  Participant(dds_domainid_t domain, const std::vector<std::pair<std::string, std::string>>& props);
  dds_entity_t get() const { return entity_.get(); }
  bool secure() const { return secure_; }
  const std::string& identity() const { return identity_; }

 private:
  JoinToken join_;  // first: released after the participant is deleted
  Entity entity_;
  bool secure_ = false;
  std::string identity_;
};

// A topic. On a secure participant whose permissions name the topic in no rule, Cyclone
// refuses to create it: the topic is then absent (permitted() false, and so is any endpoint on
// it); without security it always exists.
class Topic {
 public:
  Topic(const Participant& p, const TopicSpec& spec);
  dds_entity_t get() const { return entity_.get(); }
  TopicKind kind() const { return kind_; }
  const char* name() const { return name_; }
  bool permitted() const { return static_cast<bool>(entity_); }

 private:
  Entity entity_;
  TopicKind kind_;
  const char* name_;
};

// Waits until at least `count` matches (readers for a writer, writers for a reader), or the
// timeout: returns false on timeout (the declared fallback is the caller's).
bool wait_for_match(dds_entity_t endpoint, bool is_writer, std::chrono::milliseconds timeout,
                    int count = 1);
// Why a writer matched no reader though one exists: the QoS policies a reader requested and
// this writer does not offer ("" when none was reported).
std::string incompatible_qos_text(dds_entity_t writer);
// How many endpoints match now (readers of a writer, writers of a reader).
std::uint32_t matched_count(dds_entity_t endpoint, bool is_writer);
// Whether `endpoint` matches now an endpoint (a reader of a writer, a writer of a reader) of
// the participant `participant`. A count cannot say whose the matches are: on a domain with
// several servers, a command writer matches every server's reader.
bool matches_participant(dds_entity_t endpoint, bool is_writer, const dds_guid_t& participant);
// The participant of the writer that `reader` knows by `publication` (a sample's
// publication_handle); nullopt when that writer no longer matches.
std::optional<dds_guid_t> writer_participant(dds_entity_t reader,
                                             dds_instance_handle_t publication);
// The partitions an endpoint writes or reads in; empty: the default partition (""). A name
// with '*' or '?' is a pattern to Cyclone: see vehicle_partition (dds/messages.hpp).
using Partitions = std::vector<std::string>;

// An endpoint and, when it has partitions, the publisher (subscriber) of its own that carries
// them: Cyclone 0.10 takes the PARTITION policy from the publisher or subscriber only (a
// writer's or reader's QoS drops it). The group is declared first: the endpoint is deleted
// before it.
struct Endpoint {
  Entity group;
  Entity entity;
};

// A writer (or a reader) of topic t with the QoS of `kind` (depth: as for apply_qos), changed
// by `adjust` if given, in `partitions`. Throws NotPermitted when the participant's DDS
// permissions do not allow it (or the topic is absent for that reason): secure, Cyclone's
// access control checks the topic and every one of the partitions against the permissions.
Endpoint create_endpoint(bool is_writer, const Participant& p, const Topic& t, TopicKind kind,
                         int depth, void (*adjust)(dds_qos_t*, std::chrono::milliseconds) = nullptr,
                         std::chrono::milliseconds arg = {}, const Partitions& partitions = {});

// Makes an endpoint (a Writer or a Reader) if the participant's permissions allow it; nullopt
// when they do not. Without security, always made.
template <typename E, typename... Args>
std::optional<E> if_permitted(const Participant& p, const Topic& t, Args&&... args) {
  if (!t.permitted()) return std::nullopt;
  try {
    return std::optional<E>(std::in_place, p, t, std::forward<Args>(args)...);
  } catch (const NotPermitted&) {
    return std::nullopt;
  }
}

template <typename Msg>
class Writer {
 public:
  // `adjust`, if given, changes the kind's QoS before the writer is made.
  Writer(const Participant& p, const Topic& t, TopicKind kind, int depth = 1000,
         void (*adjust)(dds_qos_t*, std::chrono::milliseconds) = nullptr,
         std::chrono::milliseconds arg = {})
      : Writer(create_endpoint(true, p, t, kind, depth, adjust, arg)) {}
  // In `partitions` (the command topics: the vehicle's, vehicle_partition).
  Writer(const Participant& p, const Topic& t, TopicKind kind, const Partitions& partitions,
         int depth = 1000, void (*adjust)(dds_qos_t*, std::chrono::milliseconds) = nullptr,
         std::chrono::milliseconds arg = {})
      : Writer(create_endpoint(true, p, t, kind, depth, adjust, arg, partitions)) {}
  void write(const Msg& m) const { check(dds_write(entity_.get(), &m), "dds_write"); }
  // For the real-time loop: returns the code instead of throwing (a reader that stalls the
  // reliable stream makes a write time out; the loop counts it and goes on).
  dds_return_t try_write(const Msg& m) const { return dds_write(entity_.get(), &m); }
  // Ends the instance cleanly for readers (NOT_ALIVE_DISPOSED) on shutdown. Only the key
  // travels: dds_writedispose would also write the key holder as data, which a recorder of a
  // server that exits took for one more sample (and marked a server restart).
  void dispose(const Msg& key_holder) const { dds_dispose(entity_.get(), &key_holder); }
  dds_entity_t get() const { return entity_.get(); }
  bool wait_for_readers(std::chrono::milliseconds timeout, int count = 1) const {
    return wait_for_match(entity_.get(), true, timeout, count);
  }
  std::uint32_t matched_readers() const { return matched_count(entity_.get(), true); }

 private:
  explicit Writer(Endpoint e) : group_(std::move(e.group)), entity_(std::move(e.entity)) {}
  Entity group_;  // first: deleted after the writer
  Entity entity_;
};

template <typename Msg>
class Reader {
 public:
  Reader(const Participant& p, const Topic& t, TopicKind kind, int depth = 1000,
         void (*adjust)(dds_qos_t*, std::chrono::milliseconds) = nullptr,
         std::chrono::milliseconds arg = {})
      : Reader(create_endpoint(false, p, t, kind, depth, adjust, arg)) {}
  // In `partitions` (the server's command readers: those of the vehicles it serves).
  Reader(const Participant& p, const Topic& t, TopicKind kind, const Partitions& partitions,
         int depth = 1000, void (*adjust)(dds_qos_t*, std::chrono::milliseconds) = nullptr,
         std::chrono::milliseconds arg = {})
      : Reader(create_endpoint(false, p, t, kind, depth, adjust, arg, partitions)) {}
  // Takes up to one valid sample; returns false when none is waiting. Invalid samples
  // (instance state changes only) are consumed and skipped.
  bool take(Msg& out) const {
    for (;;) {
      bool valid = false, alive = true;
      if (!take_any(out, valid, alive)) return false;
      if (valid) return true;
    }
  }
  // Takes one sample, valid or not; returns false when none is waiting. `valid`: out holds
  // data (otherwise only its key fields); `alive`: the instance still has a live writer that
  // has not disposed it. A writer's last sample before it disposes comes valid and not alive.
  // `writer`, if given: the writer that sent it (its publication handle).
  bool take_any(Msg& out, bool& valid, bool& alive, dds_instance_handle_t* writer = nullptr) const {
    void* buf[1] = {&out};
    dds_sample_info_t info;
    if (dds_take(entity_.get(), buf, &info, 1, 1) <= 0) return false;
    valid = info.valid_data;
    alive = info.instance_state == DDS_IST_ALIVE;
    if (writer) *writer = info.publication_handle;
    return true;
  }
  bool take(Msg& out, dds_instance_handle_t& writer) const {
    for (;;) {
      bool valid = false, alive = true;
      if (!take_any(out, valid, alive, &writer)) return false;
      if (valid) return true;
    }
  }
  dds_entity_t get() const { return entity_.get(); }
  bool wait_for_writers(std::chrono::milliseconds timeout, int count = 1) const {
    return wait_for_match(entity_.get(), false, timeout, count);
  }

  // For a loop that polls at 10 kHz: dds_take takes the reader's lock even when nothing is
  // waiting (~0.1 us a call). watch_arrivals() installs a data-available listener that raises
  // a flag; may_have_data() clears and returns it, so the loop takes only after an arrival.
  // Clear-then-take leaves no window: a sample arriving after the flag was cleared raises it
  // again for the next poll.
  void watch_arrivals() {
    arrived_ = std::make_unique<std::atomic<bool>>(true);  // anything before the listener
    Listener listener(dds_create_listener(arrived_.get()));
    dds_lset_data_available(listener.get(), &on_data_available);
    check(dds_set_listener(entity_.get(), listener.get()), "dds_set_listener");
  }
  bool may_have_data() const { return !arrived_ || arrived_->exchange(false); }

 private:
  explicit Reader(Endpoint e) : group_(std::move(e.group)), entity_(std::move(e.entity)) {}
  static void on_data_available(dds_entity_t, void* arg) {
    static_cast<std::atomic<bool>*>(arg)->store(true);
  }
  struct Listener {
    explicit Listener(dds_listener_t* l) : l_(l) {}
    ~Listener() { dds_delete_listener(l_); }
    dds_listener_t* get() const { return l_; }
    dds_listener_t* l_;
  };
  // Declared before entity_, so the reader (and its listener) is deleted first. On the heap:
  // the listener's pointer survives a move of the Reader.
  std::unique_ptr<std::atomic<bool>> arrived_;
  Entity group_;  // before entity_: deleted after the reader
  Entity entity_;
};

// A waitset that wakes on data for any attached reader, on a change of an attached
// endpoint's matches, or on a guard condition (shutdown).
class WaitSet {
 public:
  explicit WaitSet(const Participant& p);
  void attach_reader(dds_entity_t reader);  // wakes while a sample is waiting (take them all)
  // Wakes when `endpoint` gains or loses a match (a writer's readers, a reader's writers): its
  // status condition, enabled for that status alone (no endpoint of this project's uses it
  // for another). Each wait resets the status, so the next one sleeps until the next change:
  // a caller that checks the matches after every wait misses none.
  void attach_matches(dds_entity_t endpoint, bool is_writer);
  void trigger();  // wakes a wait from another thread / signal handler
  // Waits up to timeout; returns true when something triggered.
  bool wait(std::chrono::nanoseconds timeout);

 private:
  Entity ws_;
  Entity guard_;
  std::vector<Entity> conditions_;
  std::vector<std::pair<dds_entity_t, std::uint32_t>> matches_;  // endpoint, its status bit
};

}  // namespace suspftc::dds
