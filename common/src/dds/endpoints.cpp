#include "suspftc/dds/endpoints.hpp"

#include <fmt/format.h>

#include <cstring>
#include <map>
#include <mutex>
#include <thread>
#include <vector>

#include "suspftc/dds/entity.hpp"

namespace suspftc::dds {

DdsError::DdsError(const std::string& what, dds_return_t rc)
    : std::runtime_error(what), code_(rc) {}

dds_return_t check(dds_return_t rc, const char* call) {
  if (rc < 0) throw DdsError(fmt::format("{}: {}", call, dds_strretcode(-rc)), rc);
  return rc;
}

void apply_qos(dds_qos_t* q, TopicKind kind, int depth) {
  switch (kind) {
    case TopicKind::kState:
      // depth > 0: a reader's keep-last depth; depth == 0: the server's keep-all writer.
      dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_MSECS(100));
      if (depth > 0) {
        dds_qset_history(q, DDS_HISTORY_KEEP_LAST, depth);
      } else {
        dds_qset_history(q, DDS_HISTORY_KEEP_ALL, 0);
      }
      break;
    case TopicKind::kStateBestEffort:
      // A reader only (the writer is kState's): never acknowledges, so never holds the
      // server's writer back; keeps the newest `depth` samples (at least 1).
      dds_qset_reliability(q, DDS_RELIABILITY_BEST_EFFORT, 0);
      dds_qset_history(q, DDS_HISTORY_KEEP_LAST, depth > 0 ? depth : 1);
      break;
    case TopicKind::kActuator:
      dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
      dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 1);
      // The reader's request (the most it tolerates); a controller's writer offers its own
      // lease (set_controller_lease).
      dds_qset_liveliness(q, DDS_LIVELINESS_AUTOMATIC, DDS_MSECS(kMaxControllerLease.count()));
      dds_qset_deadline(q, DDS_MSECS(kControllerDeadline.count()));
      break;
    case TopicKind::kCommand:
      dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
      dds_qset_history(q, DDS_HISTORY_KEEP_ALL, 0);
      // Bounded "keep all": a flood of commands blocks the writer, not the server's memory.
      dds_qset_resource_limits(q, 4096, DDS_LENGTH_UNLIMITED, DDS_LENGTH_UNLIMITED);
      break;
    case TopicKind::kAck:
      // Transient-local: an ack published before the client's ack reader matched the
      // server's writer (discovery is not symmetric in time) still reaches the client.
      dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
      dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 64);
      dds_qset_durability(q, DDS_DURABILITY_TRANSIENT_LOCAL);
      break;
    case TopicKind::kEvent:
      dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
      dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 256);
      break;
    case TopicKind::kStatus:
      dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
      dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 1);
      dds_qset_durability(q, DDS_DURABILITY_TRANSIENT_LOCAL);
      dds_qset_liveliness(q, DDS_LIVELINESS_AUTOMATIC, DDS_MSECS(kServerLease.count()));
      break;
  }
}

void set_controller_lease(dds_qos_t* q, std::chrono::milliseconds lease) {
  dds_qset_liveliness(q, DDS_LIVELINESS_AUTOMATIC, DDS_MSECS(lease.count()));
}

void ignore_own_participant(dds_qos_t* q, std::chrono::milliseconds) {
  dds_qset_ignorelocal(q, DDS_IGNORELOCAL_PARTICIPANT);
}

namespace {
struct Joined {
  std::string key, description;
  int count = 0;
};
std::mutex g_joined_mutex;
std::map<dds_domainid_t, Joined> g_joined;

const char* kPlain = "without security";
}  // namespace

JoinToken::JoinToken(dds_domainid_t domain, std::string key, std::string description)
    : domain_(domain) {
  std::lock_guard<std::mutex> lock(g_joined_mutex);
  Joined& j = g_joined[domain];
  if (j.count > 0 && j.key != key) {
    throw SecurityError(fmt::format(
        "this process joined domain {} {} already and cannot join it {} too: Cyclone 0.10.2 "
        "gives every participant of a process the permissions of its first secure participant "
        "on a domain; expected one identity (or none) per process and domain",
        domain, j.description, description));
  }
  if (j.count == 0) {
    j.key = std::move(key);
    j.description = std::move(description);
  }
  ++j.count;
  active_ = true;
}

void JoinToken::release() {
  if (!active_) return;
  std::lock_guard<std::mutex> lock(g_joined_mutex);
  if (--g_joined[domain_].count == 0) g_joined.erase(domain_);
  active_ = false;
}

JoinToken::~JoinToken() {
  release();
}

JoinToken::JoinToken(JoinToken&& o) noexcept
    : domain_(o.domain_), active_(std::exchange(o.active_, false)) {}

JoinToken& JoinToken::operator=(JoinToken&& o) noexcept {
  if (this != &o) {
    release();
    domain_ = o.domain_;
    active_ = std::exchange(o.active_, false);
  }
  return *this;
}

Participant::Participant(dds_domainid_t domain)
    : join_(domain, "", kPlain),
      entity_(check(dds_create_participant(domain, nullptr, nullptr), "dds_create_participant")) {}

namespace {
std::string key_of(const std::vector<std::pair<std::string, std::string>>& props) {
  std::string k;
  for (const auto& [name, value] : props) k += name + "=" + value + "\n";
  return k;
}

dds_entity_t create_with(dds_domainid_t domain,
                         const std::vector<std::pair<std::string, std::string>>& props) {
  Qos qos;
  for (const auto& [name, value] : props) dds_qset_prop(qos.get(), name.c_str(), value.c_str());
  return dds_create_participant(domain, qos.get(), nullptr);
}
}  // namespace

Participant::Participant(dds_domainid_t domain,
                         const std::vector<std::pair<std::string, std::string>>& props)
    : join_(domain, key_of(props), "with explicit security properties"),
      entity_(check(create_with(domain, props), "dds_create_participant")),
      secure_(true) {}

Participant::Participant(dds_domainid_t domain, const SecurityOptions& security)
    : join_(domain,
            security.enabled()
                ? security.dir + "\n" + security.identity + "\n" + security.governance
                : std::string(),
            security.enabled() ? fmt::format("as identity '{}' of {} ({})", security.identity,
                                             security.dir, security.governance)
                               : std::string(kPlain)) {
  if (!security.enabled()) {
    entity_ =
        Entity(check(dds_create_participant(domain, nullptr, nullptr), "dds_create_participant"));
    return;
  }
  const SecurityFiles files = check_security(security);  // throws before anything joins
  const dds_entity_t pp = create_with(domain, security_properties(files));
  if (pp < 0) {
    throw SecurityError(fmt::format(
        "DDS Security refused identity '{}' of {} ({}: {}); Cyclone's message above names the "
        "check that failed (the certificate chain, the permissions' grant, its validity, or the "
        "governance)",
        security.identity, security.dir, "dds_create_participant", dds_strretcode(-pp)));
  }
  entity_ = Entity(pp);
  secure_ = true;
  identity_ = security.identity;
}

std::string return_code_text(dds_return_t rc) {
  return dds_strretcode(rc < 0 ? -rc : rc);
}

Topic::Topic(const Participant& p, const TopicSpec& spec) : kind_(spec.kind), name_(spec.name) {
  const TopicKind kind = spec.kind;
  // The topic's QoS must be compatible with both best-effort and reliable endpoints: the
  // endpoints carry the real policies.
  Qos qos;
  apply_qos(qos.get(), kind == TopicKind::kStateBestEffort ? TopicKind::kState : kind);
  const dds_entity_t t = dds_create_topic(p.get(), spec.descriptor, spec.name, qos.get(), nullptr);
  if (t == DDS_RETCODE_NOT_ALLOWED_BY_SECURITY && p.secure()) return;  // absent: not permitted
  entity_ = Entity(check(t, "dds_create_topic"));
}

Endpoint create_endpoint(bool is_writer, const Participant& p, const Topic& t, TopicKind kind,
                         int depth, void (*adjust)(dds_qos_t*, std::chrono::milliseconds),
                         std::chrono::milliseconds arg, const Partitions& partitions) {
  auto refused = [&] {
    const std::string in = partitions.empty()
                               ? std::string()
                               : fmt::format(" in partition {}", fmt::join(partitions, ", "));
    return NotPermitted(
        fmt::format("identity '{}' may not {} {}{}: its DDS permissions do not grant it",
                    p.identity(), is_writer ? "publish" : "subscribe to", t.name(), in));
  };
  if (!t.permitted()) throw refused();
  Endpoint ep;
  dds_entity_t parent = p.get();
  if (!partitions.empty()) {
    std::vector<const char*> names;
    names.reserve(partitions.size());
    for (const auto& n : partitions) names.push_back(n.c_str());
    Qos group_qos;
    dds_qset_partition(group_qos.get(), static_cast<uint32_t>(names.size()), names.data());
    ep.group = Entity(check(is_writer ? dds_create_publisher(p.get(), group_qos.get(), nullptr)
                                      : dds_create_subscriber(p.get(), group_qos.get(), nullptr),
                            is_writer ? "dds_create_publisher" : "dds_create_subscriber"));
    parent = ep.group.get();
  }
  Qos qos;
  apply_qos(qos.get(), kind, depth);
  if (adjust) adjust(qos.get(), arg);
  const dds_entity_t e = is_writer ? dds_create_writer(parent, t.get(), qos.get(), nullptr)
                                   : dds_create_reader(parent, t.get(), qos.get(), nullptr);
  if (e == DDS_RETCODE_NOT_ALLOWED_BY_SECURITY) throw refused();
  ep.entity = Entity(check(e, is_writer ? "dds_create_writer" : "dds_create_reader"));
  return ep;
}

std::string incompatible_qos_text(dds_entity_t writer) {
  dds_offered_incompatible_qos_status_t st;
  if (dds_get_offered_incompatible_qos_status(writer, &st) < 0 || st.total_count == 0) return "";
  const char* policy = "another policy";
  switch (st.last_policy_id) {
    case DDS_DEADLINE_QOS_POLICY_ID:
      policy = "DEADLINE (the writer must offer one no longer than the reader requests)";
      break;
    case DDS_LIVELINESS_QOS_POLICY_ID:
      policy =
          "LIVELINESS (the writer must offer automatic or stronger, with a lease no longer than "
          "the reader requests)";
      break;
    case DDS_RELIABILITY_QOS_POLICY_ID:
      policy = "RELIABILITY";
      break;
    case DDS_DURABILITY_QOS_POLICY_ID:
      policy = "DURABILITY";
      break;
    default:
      break;
  }
  return fmt::format("{} reader(s) requested QoS this writer does not offer, last: {} (policy {})",
                     st.total_count, policy, st.last_policy_id);
}

std::uint32_t matched_count(dds_entity_t endpoint, bool is_writer) {
  if (is_writer) {
    dds_publication_matched_status_t st;
    check(dds_get_publication_matched_status(endpoint, &st), "dds_get_publication_matched_status");
    return st.current_count;
  }
  dds_subscription_matched_status_t st;
  check(dds_get_subscription_matched_status(endpoint, &st), "dds_get_subscription_matched_status");
  return st.current_count;
}

bool matches_participant(dds_entity_t endpoint, bool is_writer, const dds_guid_t& participant) {
  std::vector<dds_instance_handle_t> handles(16);
  for (;;) {
    const dds_return_t n =
        is_writer ? dds_get_matched_subscriptions(endpoint, handles.data(), handles.size())
                  : dds_get_matched_publications(endpoint, handles.data(), handles.size());
    check(n, is_writer ? "dds_get_matched_subscriptions" : "dds_get_matched_publications");
    const bool all = static_cast<std::size_t>(n) <= handles.size();
    handles.resize(static_cast<std::size_t>(n));
    if (all) break;  // else more matched than there was room for: again, with room
  }
  for (const dds_instance_handle_t h : handles) {
    dds_builtintopic_endpoint_t* e = is_writer ? dds_get_matched_subscription_data(endpoint, h)
                                               : dds_get_matched_publication_data(endpoint, h);
    if (!e) continue;  // unmatched since the list was taken
    const bool same = std::memcmp(&e->participant_key, &participant, sizeof participant) == 0;
    dds_builtintopic_free_endpoint(e);
    if (same) return true;
  }
  return false;
}

std::optional<dds_guid_t> writer_participant(dds_entity_t reader,
                                             dds_instance_handle_t publication) {
  dds_builtintopic_endpoint_t* e = dds_get_matched_publication_data(reader, publication);
  if (!e) return std::nullopt;
  const dds_guid_t p = e->participant_key;
  dds_builtintopic_free_endpoint(e);
  return p;
}

bool wait_for_match(dds_entity_t endpoint, bool is_writer, std::chrono::milliseconds timeout,
                    int count) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  for (;;) {
    if (matched_count(endpoint, is_writer) >= static_cast<std::uint32_t>(count)) return true;
    if (std::chrono::steady_clock::now() >= deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
}

WaitSet::WaitSet(const Participant& p)
    : ws_(check(dds_create_waitset(p.get()), "dds_create_waitset")),
      guard_(check(dds_create_guardcondition(p.get()), "dds_create_guardcondition")) {
  check(dds_waitset_attach(ws_.get(), guard_.get(), guard_.get()), "dds_waitset_attach");
}

void WaitSet::attach_reader(dds_entity_t reader) {
  Entity cond(check(dds_create_readcondition(reader, DDS_ANY_STATE), "dds_create_readcondition"));
  check(dds_waitset_attach(ws_.get(), cond.get(), reader), "dds_waitset_attach");
  conditions_.push_back(std::move(cond));
}

void WaitSet::attach_matches(dds_entity_t endpoint, bool is_writer) {
  const std::uint32_t bit =
      is_writer ? DDS_PUBLICATION_MATCHED_STATUS : DDS_SUBSCRIPTION_MATCHED_STATUS;
  check(dds_set_status_mask(endpoint, bit), "dds_set_status_mask");
  check(dds_waitset_attach(ws_.get(), endpoint, endpoint), "dds_waitset_attach");
  matches_.emplace_back(endpoint, bit);
}

void WaitSet::trigger() {
  dds_set_guardcondition(guard_.get(), true);
}

bool WaitSet::wait(std::chrono::nanoseconds timeout) {
  dds_attach_t xs[8];
  const dds_return_t n = dds_waitset_wait(ws_.get(), xs, 8, timeout.count());
  if (n < 0) throw DdsError(fmt::format("dds_waitset_wait: {}", dds_strretcode(-n)), n);
  bool guard = false;
  dds_read_guardcondition(guard_.get(), &guard);
  if (guard) dds_take_guardcondition(guard_.get(), &guard);
  // A status condition stays triggered until its status is read: reset, or every later wait
  // would return at once.
  for (const auto& [endpoint, bit] : matches_) {
    std::uint32_t status = 0;
    dds_take_status(endpoint, &status, bit);
  }
  return n > 0;
}

}  // namespace suspftc::dds
