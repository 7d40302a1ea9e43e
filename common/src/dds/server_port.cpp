// A vehicle's port on its server's domain (ServerPort): the vehicle's loop writes its samples,
// acks, events and status through the domain's writers and takes what its mailbox holds.
#include <fmt/format.h>

#include <chrono>
#include <deque>
#include <functional>
#include <mutex>
#include <optional>
#include <string>

#include "server_domain.hpp"
#include "suspftc/dds/messages.hpp"
#include "suspftc/dds/server.hpp"

namespace suspftc::dds {

namespace {
using Clock = std::chrono::steady_clock;
}  // namespace

struct ServerPort::Impl {
  Impl(std::shared_ptr<ServerDomain> shared, const ServerOptions& o)
      : domain_holder(std::move(shared)), d(*domain_holder->impl_), options(o) {
    Mailbox* b = d.mailbox_of(o.vehicle_id);
    if (!b) {
      throw std::invalid_argument(
          fmt::format("vehicle '{}' is not one of this server's vehicles", o.vehicle_id));
    }
    box = b;
  }

  template <typename Msg>
  bool write(const Writer<Msg>& w, const Msg& m, std::uint64_t& failures, const char* topic) {
    const dds_return_t rc = w.try_write(m);
    if (rc == DDS_RETCODE_OK) return true;
    if (write_failures.total() == 0)
      write_failures.first = fmt::format("{}: {}", topic, dds::return_code_text(rc));
    ++failures;
    return false;
  }

  std::shared_ptr<ServerDomain> domain_holder;
  ServerDomain::Impl& d;
  Mailbox* box = nullptr;
  ServerOptions options;
  Sender command_sender, answer_sender;
  dds_instance_handle_t last_answer_writer = 0;
  std::uint64_t seen_lost_writer_changes = 0;
  WriteFailures write_failures;
  bool given_up = false;
};

namespace {
DomainOptions domain_of(const ServerOptions& o) {
  DomainOptions d;
  d.domain = o.domain;
  d.vehicle_ids = {o.vehicle_id};
  d.state_writer_depth = o.state_writer_depth;
  d.actuator_reader_depth = o.actuator_reader_depth;
  d.security = o.security;
  d.claim_window = o.claim_window;
  return d;
}
}  // namespace

ServerPort::ServerPort(std::shared_ptr<ServerDomain> domain, const ServerOptions& o)
    : impl_(std::make_unique<Impl>(std::move(domain), o)) {}

ServerPort::ServerPort(const ServerOptions& o)
    : ServerPort(std::make_shared<ServerDomain>(domain_of(o)), o) {}

ServerPort::~ServerPort() {
  on_answers(nullptr);  // the handler refers to this vehicle's loop: no call of it runs now
  // Given up: leaving the instances alone (the writers are the domain's), the other server's
  // samples keep them alive for every reader.
  if (impl_->given_up) return;
  suspftc_msg_VehicleState state{};
  put_string(state.vehicle_id, impl_->options.vehicle_id);
  impl_->d.state_writer.dispose(state);
  suspftc_msg_ServerStatus status{};
  put_string(status.vehicle_id, impl_->options.vehicle_id);
  impl_->d.status_writer.dispose(status);
}

int ServerPort::write_state(const Sample& s) {
  suspftc_msg_VehicleState m;
  to_msg(s, impl_->options.vehicle_id, impl_->options.sample_period_s, m);
  return impl_->d.state_writer.try_write(m);
}

std::string ServerPort::return_code_text(int rc) {
  return dds::return_code_text(rc);
}

bool ServerPort::write_ack(const CommandAck& ack) {
  suspftc_msg_CommandAck m{};
  to_msg(ack, m);
  return impl_->write(impl_->d.ack_writer, m, impl_->write_failures.ack, "ack");
}

bool ServerPort::write_event(const EventReport& event) {
  suspftc_msg_SimEventMsg m{};
  to_msg(event, m);
  return impl_->write(impl_->d.event_writer, m, impl_->write_failures.event, "event");
}

bool ServerPort::write_status(const ServerStatus& status) {
  suspftc_msg_ServerStatus m{};
  to_msg(status, m);
  const ServerIdentity& id = impl_->d.identity;
  put_string(m.server_host, id.host);
  m.server_pid = id.pid;
  m.server_claimed_unix_ns = id.claimed_unix_ns;
  return impl_->write(impl_->d.status_writer, m, impl_->write_failures.status, "status");
}

const ServerIdentity& ServerPort::identity() const {
  return impl_->d.identity;
}

std::optional<ServerIdentity> ServerPort::rival() {
  Impl& im = *impl_;
  if (!im.d.status_reader || im.given_up) return std::nullopt;
  std::deque<Mailbox::Rival> got;
  {
    std::lock_guard<std::mutex> bl(im.box->m);
    got.swap(im.box->rivals);
  }
  std::optional<ServerIdentity> seen;
  for (auto& r : got) {
    if (r.alive) {
      seen = std::move(r.identity);
    } else {
      seen.reset();
    }
  }
  return seen;  // whatever claim time it names: the caller keeps the vehicle (a forged
                // sample can name any)
}

void ServerPort::give_up() {
  impl_->given_up = true;
}

bool ServerPort::claim_checked() const {
  return impl_->d.status_reader.has_value();
}

const WriteFailures& ServerPort::write_failures() const {
  return impl_->write_failures;
}

std::optional<IncomingCommand> ServerPort::next_command() {
  Impl& im = *impl_;
  std::optional<Mailbox::Command> c;
  {
    std::lock_guard<std::mutex> bl(im.box->m);
    if (im.box->commands.empty()) return std::nullopt;
    c.emplace(std::move(im.box->commands.front()));
    im.box->commands.pop_front();
  }
  im.command_sender = std::move(c->sender);
  return std::move(c->command);
}

const Sender& ServerPort::last_command_sender() const {
  return impl_->command_sender;
}

const Sender& ServerPort::last_answer_sender() const {
  return impl_->answer_sender;
}

bool ServerPort::secure() const {
  return impl_->d.identities.has_value();
}

std::optional<IncomingAnswer> ServerPort::next_answer() {
  Impl& im = *impl_;
  std::lock_guard<std::mutex> bl(im.box->m);
  if (im.box->answers.empty()) return std::nullopt;
  Mailbox::Answer a = std::move(im.box->answers.front());
  im.box->answers.pop_front();
  im.last_answer_writer = a.writer;
  im.answer_sender = std::move(a.sender);
  return std::move(a.answer);
}

std::uint64_t ServerPort::last_answer_writer() const {
  return impl_->last_answer_writer;
}

bool ServerPort::writer_gone(std::uint64_t writer) const {
  return writer != 0 && impl_->d.writer_lost(writer);
}

void ServerPort::wait_for_commands(std::chrono::nanoseconds timeout) {
  Mailbox& b = *impl_->box;
  std::unique_lock<std::mutex> bl(b.m);
  b.cv.wait_for(bl, timeout, [&] { return b.woken || !b.commands.empty(); });
  b.woken = false;
}

bool ServerPort::wait_for_commands_until(Clock::time_point deadline) {
  Mailbox& b = *impl_->box;
  std::unique_lock<std::mutex> bl(b.m);
  const bool woken = b.cv.wait_until(bl, deadline, [&] { return b.woken || !b.commands.empty(); });
  b.woken = false;
  return !woken;
}

void ServerPort::wait_for_answers(std::chrono::nanoseconds timeout) {
  Impl& im = *impl_;
  Mailbox& b = *im.box;
  std::unique_lock<std::mutex> bl(b.m);
  b.cv.wait_for(bl, timeout, [&] {
    return b.woken || !b.answers.empty() || b.lost_writer_changes != im.seen_lost_writer_changes;
  });
  im.seen_lost_writer_changes = b.lost_writer_changes;
  b.woken = false;
}

void ServerPort::on_answers(std::function<bool()> handler) {
  Mailbox& b = *impl_->box;
  std::unique_lock<std::mutex> bl(b.m);
  ++b.handler_change_waits;
  b.cv.wait(bl, [&] { return b.handler_calls == 0; });
  --b.handler_change_waits;
  b.answer_handler = std::move(handler);
}

void ServerPort::hand_answers_over(bool on) {
  Mailbox& b = *impl_->box;
  const std::lock_guard<std::mutex> bl(b.m);
  b.hand_over = on;
}

void ServerPort::wake() {
  Mailbox& b = *impl_->box;
  {
    std::lock_guard<std::mutex> bl(b.m);
    b.woken = true;
  }
  b.cv.notify_all();
}

std::uint32_t ServerPort::state_readers() const {
  return impl_->d.state_writer.matched_readers();
}

}  // namespace suspftc::dds
