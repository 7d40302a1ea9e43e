#include "suspftc/dds/security.hpp"

#include <fmt/format.h>
#include <openssl/bio.h>
#include <openssl/err.h>
#include <openssl/evp.h>
#include <openssl/pem.h>
#include <openssl/pkcs7.h>
#include <openssl/x509.h>
#include <openssl/x509_vfy.h>

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <memory>
#include <optional>
#include <sstream>

namespace suspftc::dds {
namespace fs = std::filesystem;
namespace {

template <typename T, void (*F)(T*)>
struct Free {
  void operator()(T* p) const { F(p); }
};
using X509Ptr = std::unique_ptr<X509, Free<X509, X509_free>>;
using KeyPtr = std::unique_ptr<EVP_PKEY, Free<EVP_PKEY, EVP_PKEY_free>>;
using BioPtr = std::unique_ptr<BIO, Free<BIO, BIO_free_all>>;
using Pkcs7Ptr = std::unique_ptr<PKCS7, Free<PKCS7, PKCS7_free>>;
using StorePtr = std::unique_ptr<X509_STORE, Free<X509_STORE, X509_STORE_free>>;

// OpenSSL's reason for the last failure ("" when it gave none); clears its error queue.
std::string openssl_reason() {
  const unsigned long e = ERR_peek_last_error();
  ERR_clear_error();
  if (e == 0) return "";
  char buf[256];
  ERR_error_string_n(e, buf, sizeof buf);
  return fmt::format(" ({})", buf);
}

std::string asn1_time_text(const ASN1_TIME* t) {
  BioPtr b(BIO_new(BIO_s_mem()));
  ASN1_TIME_print(b.get(), t);
  char* data = nullptr;
  const long n = BIO_get_mem_data(b.get(), &data);
  return std::string(data, static_cast<std::size_t>(std::max(n, 0L)));
}

std::string require_file(const fs::path& p, const std::string& expected) {
  std::error_code ec;
  if (!fs::is_regular_file(p, ec)) {
    throw SecurityError(fmt::format("{}: no such file; expected {}", p.string(), expected));
  }
  if (fs::file_size(p, ec) == 0) {
    throw SecurityError(fmt::format("{}: empty; expected {}", p.string(), expected));
  }
  return fs::absolute(p).lexically_normal().string();
}

BioPtr open_file(const std::string& path, const std::string& expected) {
  BioPtr b(BIO_new_file(path.c_str(), "r"));
  if (!b) {
    throw SecurityError(
        fmt::format("{}: cannot be read{}; expected {}", path, openssl_reason(), expected));
  }
  return b;
}

X509Ptr read_certificate(const std::string& path, const std::string& expected) {
  BioPtr b = open_file(path, expected);
  X509Ptr c(PEM_read_bio_X509(b.get(), nullptr, nullptr, nullptr));
  if (!c) {
    throw SecurityError(
        fmt::format("{}: not a PEM certificate{}; expected {}", path, openssl_reason(), expected));
  }
  return c;
}

KeyPtr read_key(const std::string& path) {
  const std::string expected = "the identity's unencrypted PEM private key";
  BioPtr b = open_file(path, expected);
  // No password prompt: an encrypted key is refused here (Cyclone would need auth.password).
  auto no_password = [](char*, int, int, void*) { return 0; };
  KeyPtr k(PEM_read_bio_PrivateKey(b.get(), nullptr, no_password, nullptr));
  if (!k) {
    throw SecurityError(
        fmt::format("{}: not a PEM private key{}; expected {}", path, openssl_reason(), expected));
  }
  return k;
}

// Whether `cert` is valid now; throws naming the file otherwise.
void require_current(const X509* cert, const std::string& path) {
  if (X509_cmp_current_time(X509_get0_notBefore(cert)) >= 0) {
    throw SecurityError(fmt::format("{}: not valid before {}; expected a certificate valid now",
                                    path, asn1_time_text(X509_get0_notBefore(cert))));
  }
  if (X509_cmp_current_time(X509_get0_notAfter(cert)) <= 0) {
    throw SecurityError(fmt::format(
        "{}: expired on {}; expected a certificate valid now (scripts/make-pki.sh issues new "
        "ones)",
        path, asn1_time_text(X509_get0_notAfter(cert))));
  }
}

// An S/MIME document signed by `ca` (openssl smime -sign -text); throws otherwise.
void require_signed(const std::string& path, X509* ca, const std::string& ca_path,
                    const std::string& what) {
  const std::string expected =
      fmt::format("{} as an S/MIME document signed by the permissions CA {}", what, ca_path);
  BioPtr in = open_file(path, expected);
  BIO* content_raw = nullptr;
  Pkcs7Ptr p7(SMIME_read_PKCS7(in.get(), &content_raw));
  BioPtr content(content_raw);
  if (!p7) {
    throw SecurityError(
        fmt::format("{}: not an S/MIME document{}; expected {}", path, openssl_reason(), expected));
  }
  StorePtr store(X509_STORE_new());
  X509_STORE_add_cert(store.get(), ca);
  BioPtr out(BIO_new(BIO_s_mem()));
  if (PKCS7_verify(p7.get(), nullptr, store.get(), content.get(), out.get(), 0) != 1) {
    throw SecurityError(fmt::format("{}: not signed by the permissions CA {}{}; expected {}", path,
                                    ca_path, openssl_reason(), expected));
  }
}

std::string names_in(const fs::path& identities) {
  std::vector<std::string> names;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(identities, ec)) {
    if (e.is_directory()) names.push_back(e.path().filename().string());
  }
  std::sort(names.begin(), names.end());
  return names.empty() ? std::string("(none)") : fmt::format("{}", fmt::join(names, ", "));
}

std::string name_entry(X509_NAME* name, int nid) {
  char buf[1025];  // X.520's longest (description: 1024); a longer one is cut here
  const int n = X509_NAME_get_text_by_NID(name, nid, buf, sizeof buf);
  return n > 0 ? std::string(buf, static_cast<std::size_t>(n)) : std::string();
}

// The vehicles a subject grants (make-pki.sh --vehicles): its `description`, the ids separated
// by spaces; nullopt (every vehicle) when it has none. The subject is what authenticates: the
// participant's GUID prefix is its hash (prefix_of), so a certificate with another vehicle set
// is another identity, and the identity CA signed this one.
std::optional<std::vector<std::string>> vehicles_of(X509_NAME* name) {
  if (X509_NAME_get_index_by_NID(name, NID_description, -1) < 0) return std::nullopt;
  std::vector<std::string> ids;
  std::istringstream in(name_entry(name, NID_description));
  for (std::string id; in >> id;) ids.push_back(id);
  return ids;  // empty: a description with no id grants no vehicle
}

std::array<std::uint8_t, 6> prefix_of(X509* cert) {
  unsigned char* der = nullptr;
  const int n = i2d_X509_NAME(X509_get_subject_name(cert), &der);
  if (n <= 0) throw SecurityError("i2d_X509_NAME failed" + openssl_reason());
  unsigned char h[EVP_MAX_MD_SIZE];
  unsigned int len = 0;
  const int ok = EVP_Digest(der, static_cast<std::size_t>(n), h, &len, EVP_sha256(), nullptr);
  OPENSSL_free(der);
  if (ok != 1) throw SecurityError("SHA-256 failed" + openssl_reason());
  // As the authentication plugin adjusts a participant's GUID: a set top bit, then the first 47
  // bits of the hash.
  std::array<std::uint8_t, 6> p{};
  std::uint8_t carry = 0x80;
  for (std::size_t i = 0; i < p.size(); ++i) {
    p[i] = static_cast<std::uint8_t>(carry | (h[i] >> 1));
    carry = static_cast<std::uint8_t>(h[i] << 7);
  }
  return p;
}

fs::path governance_path(const SecurityOptions& o) {
  const fs::path g(o.governance);
  return g.is_absolute() ? g : fs::path(o.dir) / g;
}

}  // namespace

SecurityFiles check_security(const SecurityOptions& o) {
  const fs::path dir(o.dir);
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) {
    throw SecurityError(fmt::format(
        "--security {}: no such folder; expected the PKI folder that scripts/make-pki.sh makes",
        o.dir));
  }
  const fs::path identities = dir / "identities";
  if (o.identity.empty()) {
    throw SecurityError(fmt::format(
        "--security {} needs --identity NAME (or SUSPFTC_IDENTITY); expected one of: {}", o.dir,
        names_in(identities)));
  }
  const fs::path id = identities / o.identity;
  if (o.identity.find('/') != std::string::npos || !fs::is_directory(id, ec)) {
    throw SecurityError(fmt::format("--identity {}: not an identity of {}; expected one of: {}",
                                    o.identity, identities.string(), names_in(identities)));
  }
  SecurityFiles f;
  f.identity_ca = require_file(dir / "identity_ca.pem", "the identity CA's certificate (PEM)");
  f.permissions_ca =
      require_file(dir / "permissions_ca.pem", "the permissions CA's certificate (PEM)");
  f.governance = require_file(governance_path(o), "the governance document (S/MIME)");
  f.certificate = require_file(id / "cert.pem", "the identity's certificate (PEM)");
  f.private_key = require_file(id / "key.pem", "the identity's private key (PEM)");
  f.permissions = require_file(id / "permissions.p7s", "the identity's permissions (S/MIME)");

  const X509Ptr identity_ca = read_certificate(f.identity_ca, "the identity CA's certificate");
  const X509Ptr permissions_ca =
      read_certificate(f.permissions_ca, "the permissions CA's certificate");
  const X509Ptr cert = read_certificate(f.certificate, "the identity's certificate");
  const KeyPtr key = read_key(f.private_key);
  if (X509_verify(cert.get(), X509_get0_pubkey(identity_ca.get())) != 1) {
    ERR_clear_error();
    throw SecurityError(
        fmt::format("{}: not issued by the identity CA {}; expected a certificate that CA signed",
                    f.certificate, f.identity_ca));
  }
  require_current(cert.get(), f.certificate);
  if (X509_check_private_key(cert.get(), key.get()) != 1) {
    ERR_clear_error();
    throw SecurityError(
        fmt::format("{}: not the private key of {}; expected the key of that "
                    "certificate",
                    f.private_key, f.certificate));
  }
  require_signed(f.governance, permissions_ca.get(), f.permissions_ca, "the governance");
  require_signed(f.permissions, permissions_ca.get(), f.permissions_ca, "the permissions");
  return f;
}

std::vector<std::pair<std::string, std::string>> security_properties(const SecurityFiles& f) {
  auto file = [](const std::string& p) { return "file:" + p; };
  return {
      {"dds.sec.auth.library.path", "dds_security_auth"},
      {"dds.sec.auth.library.init", "init_authentication"},
      {"dds.sec.auth.library.finalize", "finalize_authentication"},
      {"dds.sec.crypto.library.path", "dds_security_crypto"},
      {"dds.sec.crypto.library.init", "init_crypto"},
      {"dds.sec.crypto.library.finalize", "finalize_crypto"},
      {"dds.sec.access.library.path", "dds_security_ac"},
      {"dds.sec.access.library.init", "init_access_control"},
      {"dds.sec.access.library.finalize", "finalize_access_control"},
      {"dds.sec.auth.identity_ca", file(f.identity_ca)},
      {"dds.sec.auth.private_key", file(f.private_key)},
      {"dds.sec.auth.identity_certificate", file(f.certificate)},
      {"dds.sec.access.permissions_ca", file(f.permissions_ca)},
      {"dds.sec.access.governance", file(f.governance)},
      {"dds.sec.access.permissions", file(f.permissions)},
  };
}

IdentityDirectory::IdentityDirectory(const SecurityOptions& o) {
  const fs::path dir(o.dir);
  const X509Ptr ca =
      read_certificate(require_file(dir / "identity_ca.pem", "the identity CA's certificate (PEM)"),
                       "the identity CA's certificate");
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir / "identities", ec)) {
    const fs::path p = e.path() / "cert.pem";
    if (!fs::is_regular_file(p, ec)) continue;
    BioPtr b(BIO_new_file(p.c_str(), "r"));
    X509Ptr c(b ? PEM_read_bio_X509(b.get(), nullptr, nullptr, nullptr) : nullptr);
    // Only what the identity CA issued: nothing else can authenticate anyway.
    if (!c || X509_verify(c.get(), X509_get0_pubkey(ca.get())) != 1) {
      ERR_clear_error();
      continue;
    }
    X509_NAME* name = X509_get_subject_name(c.get());
    Sender s{true, name_entry(name, NID_commonName), name_entry(name, NID_organizationalUnitName),
             vehicles_of(name)};
    if (s.identity.empty()) continue;
    entries_.emplace_back(prefix_of(c.get()), std::move(s));
  }
}

Sender IdentityDirectory::find(const std::uint8_t* guid16) const {
  for (const auto& [prefix, sender] : entries_) {
    if (std::memcmp(prefix.data(), guid16, prefix.size()) == 0) return sender;
  }
  return Sender{true, {}, {}, {}};
}

std::array<std::uint8_t, 6> IdentityDirectory::guid_prefix_of(const std::string& path) {
  const X509Ptr c = read_certificate(path, "a certificate");
  return prefix_of(c.get());
}

}  // namespace suspftc::dds
