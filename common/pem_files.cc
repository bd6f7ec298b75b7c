#include "common/pem_files.h"

#include <openssl/bio.h>
#include <openssl/err.h>
#include <openssl/evp.h>
#include <openssl/pem.h>
#include <openssl/ssl.h>
#include <openssl/x509.h>

#include <ctime>
#include <memory>
#include <utility>
#include <vector>

#include "absl/status/status.h"
#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "common/file_util.h"

namespace stylemotion {
namespace {

struct BioFree {
  void operator()(BIO* bio) const { BIO_free(bio); }
};
struct X509Free {
  void operator()(X509* x509) const { X509_free(x509); }
};
struct KeyFree {
  void operator()(EVP_PKEY* key) const { EVP_PKEY_free(key); }
};
struct SslContextFree {
  void operator()(SSL_CTX* context) const { SSL_CTX_free(context); }
};
using Bio = std::unique_ptr<BIO, BioFree>;
using Certificate = std::unique_ptr<X509, X509Free>;
using PrivateKey = std::unique_ptr<EVP_PKEY, KeyFree>;

Bio MemoryBio(const std::string& text) {
  return Bio(BIO_new_mem_buf(text.data(), static_cast<int>(text.size())));
}

// Never asks for a passphrase: an encrypted key fails to parse.
int NoPassphrase(char*, int, int, void*) { return 0; }

absl::Status Refused(const std::string& flag, const std::string& message) {
  ERR_clear_error();  // OpenSSL's queue holds the parse failure
  return absl::InvalidArgumentError(absl::StrCat("--", flag, ": ", message));
}

absl::StatusOr<std::string> ReadFlagFile(const std::string& path,
                                         const std::string& flag) {
  absl::StatusOr<std::string> text = ReadSmallFile(path);
  if (!text.ok()) {
    return absl::Status(
        text.status().code(),
        absl::StrCat("--", flag, ": ", text.status().message()));
  }
  return text;
}

// Every certificate of `pem` (at least one), or why not.
absl::StatusOr<std::vector<Certificate>> ParseCertificates(
    const std::string& pem, const std::string& path, const std::string& flag,
    const char* kind) {
  if (!absl::StrContains(pem, "-----BEGIN CERTIFICATE-----")) {
    return Refused(flag,
                   absl::StrCat(path, " holds no PEM ", kind,
                                " (no '-----BEGIN CERTIFICATE-----' line)"));
  }
  std::vector<Certificate> certificates;
  Bio bio = MemoryBio(pem);
  while (X509* x509 = PEM_read_bio_X509(bio.get(), nullptr, nullptr, nullptr))
    certificates.emplace_back(x509);
  // The loop ends at the end of the text (PEM_R_NO_START_LINE) or at a block
  // that does not parse.
  const unsigned long error = ERR_peek_last_error();
  if (certificates.empty() ||
      (error != 0 && ERR_GET_REASON(error) != PEM_R_NO_START_LINE)) {
    return Refused(flag, absl::StrCat(path, " holds a PEM ", kind,
                                      " that does not parse"));
  }
  ERR_clear_error();
  return certificates;
}

// What a memory BIO holds after `print` wrote to it; `fallback` when it wrote
// nothing.
template <typename Print>
std::string Printed(Print print, const char* fallback) {
  Bio out(BIO_new(BIO_s_mem()));
  std::string text;
  if (out != nullptr && print(out.get())) {
    char* data = nullptr;
    const long size = BIO_get_mem_data(out.get(), &data);
    if (size > 0) text.assign(data, static_cast<size_t>(size));
  }
  ERR_clear_error();
  return text.empty() ? fallback : text;
}

std::string Summary(X509* certificate) {
  const std::string subject = Printed(
      [&](BIO* out) {
        return X509_NAME_print_ex(out, X509_get_subject_name(certificate), 0,
                                  XN_FLAG_RFC2253) >= 0;
      },
      "(no subject)");
  const std::string expiry = Printed(
      [&](BIO* out) {
        return ASN1_TIME_print(out, X509_get0_notAfter(certificate)) == 1;
      },
      "(unknown)");
  return absl::StrCat(subject, ", valid until ", expiry);
}

int64_t NotAfterUnixSeconds(X509* certificate) {
  std::tm time = {};
  if (ASN1_TIME_to_tm(X509_get0_notAfter(certificate), &time) != 1) {
    ERR_clear_error();
    return 0;
  }
  return static_cast<int64_t>(timegm(&time));  // the fields are UTC
}

// Why OpenSSL's TLS layer refuses the pair, which it checks for more than
// parsing (its security level refuses e.g. a 768-bit RSA key or an MD5
// signature), or empty; gRPC would otherwise fail every handshake with it.
std::string TlsLayerRefusal(const std::vector<Certificate>& chain,
                            EVP_PKEY* key) {
  std::unique_ptr<SSL_CTX, SslContextFree> context(SSL_CTX_new(TLS_method()));
  if (context == nullptr) return "no TLS context could be made";
  const auto reason = [] {
    const char* text = ERR_reason_error_string(ERR_peek_last_error());
    std::string reason = text != nullptr ? text : "refused";
    ERR_clear_error();
    return reason;
  };
  if (SSL_CTX_use_certificate(context.get(), chain.front().get()) != 1) {
    return absl::StrCat("its certificate: ", reason());
  }
  for (size_t i = 1; i < chain.size(); ++i) {
    if (SSL_CTX_add1_chain_cert(context.get(), chain[i].get()) != 1) {
      return absl::StrCat("certificate ", i + 1, " of its chain: ", reason());
    }
  }
  if (SSL_CTX_use_PrivateKey(context.get(), key) != 1 ||
      SSL_CTX_check_private_key(context.get()) != 1) {
    return absl::StrCat("its key: ", reason());
  }
  return "";
}

}  // namespace

absl::StatusOr<PemKeyCertPair> ReadCertificateAndKey(
    const std::string& cert_path, const std::string& cert_flag,
    const std::string& key_path, const std::string& key_flag) {
  absl::StatusOr<std::string> chain = ReadFlagFile(cert_path, cert_flag);
  if (!chain.ok()) return chain.status();
  absl::StatusOr<std::vector<Certificate>> certificates =
      ParseCertificates(*chain, cert_path, cert_flag, "certificate");
  if (!certificates.ok()) return certificates.status();

  absl::StatusOr<std::string> key_pem = ReadFlagFile(key_path, key_flag);
  if (!key_pem.ok()) return key_pem.status();
  if (!absl::StrContains(*key_pem, "PRIVATE KEY-----")) {
    return Refused(key_flag,
                   absl::StrCat(key_path,
                                " holds no PEM private key (no '-----BEGIN "
                                "... PRIVATE KEY-----' line)"));
  }
  // PKCS#8 and the older OpenSSL form, respectively.
  if (absl::StrContains(*key_pem, "-----BEGIN ENCRYPTED PRIVATE KEY-----") ||
      absl::StrContains(*key_pem, "Proc-Type: 4,ENCRYPTED")) {
    return Refused(key_flag,
                   absl::StrCat(key_path,
                                " is encrypted; give it unencrypted (no one "
                                "is there to type a passphrase), e.g. "
                                "`openssl pkey -in KEY -out KEY.plain`"));
  }
  Bio bio = MemoryBio(*key_pem);
  PrivateKey key(
      PEM_read_bio_PrivateKey(bio.get(), nullptr, NoPassphrase, nullptr));
  if (key == nullptr) {
    return Refused(key_flag, absl::StrCat(key_path,
                                          " holds a private key that does "
                                          "not parse"));
  }
  if (X509_check_private_key(certificates->front().get(), key.get()) != 1) {
    return Refused(key_flag,
                   absl::StrCat(key_path,
                                " is not the key of the first certificate in "
                                "--",
                                cert_flag, " (", cert_path, ")"));
  }
  if (const std::string refusal = TlsLayerRefusal(*certificates, key.get());
      !refusal.empty()) {
    return Refused(cert_flag,
                   absl::StrCat(cert_path, " (with --", key_flag,
                                "): OpenSSL's TLS refuses ", refusal));
  }
  return PemKeyCertPair{*std::move(chain), *std::move(key_pem),
                        Summary(certificates->front().get()),
                        NotAfterUnixSeconds(certificates->front().get())};
}

absl::StatusOr<std::string> ReadCaCertificates(const std::string& path,
                                               const std::string& flag) {
  absl::StatusOr<std::string> pem = ReadFlagFile(path, flag);
  if (!pem.ok()) return pem.status();
  absl::StatusOr<std::vector<Certificate>> certificates =
      ParseCertificates(*pem, path, flag, "CA certificate");
  if (!certificates.ok()) return certificates.status();
  return pem;
}

}  // namespace stylemotion
