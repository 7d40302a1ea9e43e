#pragma once
// Move-only owners of Cyclone DDS entities (C API). One function maps every negative return
// code to an exception naming the call; destructors tolerate handles already deleted (a
// participant's deletion deletes its children). Members of composite owners are declared
// parent first, so children are deleted first.
#include <dds/dds.h>

#include <stdexcept>
#include <string>
#include <utility>

namespace suspftc::dds {

class DdsError : public std::runtime_error {
 public:
  DdsError(const std::string& what, dds_return_t rc);
  dds_return_t code() const { return code_; }

 private:
  dds_return_t code_;
};

// Returns rc when it is not an error; throws DdsError("call: reason") otherwise.
dds_return_t check(dds_return_t rc, const char* call);

class Entity {
 public:
  Entity() = default;
  explicit Entity(dds_entity_t handle) : handle_(handle) {}
  ~Entity() { reset(); }
  Entity(Entity&& o) noexcept : handle_(std::exchange(o.handle_, 0)) {}
  Entity& operator=(Entity&& o) noexcept {
    if (this != &o) {
      reset();
      handle_ = std::exchange(o.handle_, 0);
    }
    return *this;
  }
  Entity(const Entity&) = delete;
  Entity& operator=(const Entity&) = delete;

  dds_entity_t get() const { return handle_; }
  explicit operator bool() const { return handle_ > 0; }
  void reset() {
    if (handle_ > 0) dds_delete(handle_);  // an already-deleted handle returns an error: fine
    handle_ = 0;
  }

 private:
  dds_entity_t handle_ = 0;
};

// A QoS object, freed on scope exit.
class Qos {
 public:
  Qos() : qos_(dds_create_qos()) {}
  ~Qos() { dds_delete_qos(qos_); }
  Qos(const Qos&) = delete;
  Qos& operator=(const Qos&) = delete;
  dds_qos_t* get() const { return qos_; }

 private:
  dds_qos_t* qos_;
};

}  // namespace suspftc::dds
