#pragma once
// DDS Security for one participant: Cyclone's authentication, access control and
// cryptography plugins (libddsc0debian ships them), set in the process through the
// participant's QoS properties (dds.sec.*) from a PKI folder made by scripts/make-pki.sh, so
// one process chooses its identity at run time and no Cyclone configuration file is needed
// per identity. Plain C++ (no Cyclone type): the server, the clients and the command lines see
// it.
//
// The folder (docs/security.md):
//   DIR/identity_ca.pem, DIR/permissions_ca.pem, DIR/<governance> (default governance.p7s),
//   DIR/identities/NAME/{cert.pem, key.pem, permissions.p7s}
#include <array>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "suspftc/service/commands.hpp"

namespace suspftc::dds {

struct SecurityOptions {
  std::string dir;       // the PKI folder; empty: security off, the participant is as before
  std::string identity;  // a folder of DIR/identities
  std::string governance = "governance.p7s";  // a file of DIR (or a path)
  bool enabled() const { return !dir.empty(); }
};

// A security setting that cannot work (a missing or invalid file, an unknown identity): the
// message names the file and says what was expected. Thrown before the participant joins.
class SecurityError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};
// This participant's permissions do not allow what was asked (publishing or subscribing to a
// topic); the message names the identity and the topic.
class NotPermitted : public SecurityError {
 public:
  using SecurityError::SecurityError;
};

// The files a participant with `options` reads, each checked: it exists and is what it should
// be (certificates and keys parse, the key is the certificate's, the certificate is issued by
// the identity CA and valid now, governance and permissions are S/MIME documents signed by the
// permissions CA). Throws SecurityError otherwise.
struct SecurityFiles {
  std::string identity_ca, permissions_ca, governance, certificate, private_key, permissions;
};
SecurityFiles check_security(const SecurityOptions& options);

// The participant's QoS properties that turn security on, as (name, value): the three plugin
// libraries and the six documents (values "file:PATH").
std::vector<std::pair<std::string, std::string>> security_properties(const SecurityFiles& files);

// The identities of a PKI folder (DIR/identities/*/cert.pem, those the identity CA issued),
// found by the GUID of a participant that authenticated with one: Cyclone's authentication
// plugin derives the first 48 bits of a secure participant's GUID from the SHA-256 of its
// certificate's subject (DDS Security 1.1, 9.3.3) and checks them in the handshake.
class IdentityDirectory {
 public:
  explicit IdentityDirectory(const SecurityOptions& options);
  // The identity (its role and vehicles) whose certificate gives this GUID prefix; an authenticated
  // Sender with an empty identity when none does.
  Sender find(const std::uint8_t* guid16) const;
  // The GUID prefix a participant with this certificate gets (6 bytes, network order).
  static std::array<std::uint8_t, 6> guid_prefix_of(const std::string& certificate_pem_path);
  std::size_t size() const { return entries_.size(); }

 private:
  std::vector<std::pair<std::array<std::uint8_t, 6>, Sender>> entries_;
};

}  // namespace suspftc::dds
