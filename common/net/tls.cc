#include "common/net/tls.h"

#include <fcntl.h>
#include <netdb.h>
#include <openssl/err.h>
#include <openssl/pem.h>
#include <openssl/ssl.h>
#include <openssl/x509.h>
#include <openssl/x509v3.h>
#include <poll.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <ctime>
#include <fstream>
#include <memory>
#include <sstream>

#include "absl/strings/str_cat.h"

namespace oldex::net {
namespace {

template <typename T, void (*Free)(T*)>
struct Deleter {
  void operator()(T* p) const { Free(p); }
};
using X509Ptr = std::unique_ptr<X509, Deleter<X509, X509_free>>;
using KeyPtr = std::unique_ptr<EVP_PKEY, Deleter<EVP_PKEY, EVP_PKEY_free>>;
using BioPtr = std::unique_ptr<BIO, Deleter<BIO, BIO_free_all>>;
using CtxPtr = std::unique_ptr<SSL_CTX, Deleter<SSL_CTX, SSL_CTX_free>>;
using SslPtr = std::unique_ptr<SSL, Deleter<SSL, SSL_free>>;

// OpenSslError: the reason of the oldest queued OpenSSL error ("" when none); clears the queue.
std::string OpenSslError() {
  const unsigned long code = ERR_get_error();
  ERR_clear_error();
  if (code == 0) return "";
  const char* reason = ERR_reason_error_string(code);
  return reason ? reason : absl::StrCat("OpenSSL error ", code);
}

std::string TimeText(const ASN1_TIME* t) {
  std::tm tm{};
  if (!ASN1_TIME_to_tm(t, &tm)) return "?";
  char text[32];
  std::strftime(text, sizeof text, "%Y-%m-%d %H:%M:%S UTC", &tm);
  return text;
}

std::string Describe(X509* x) {
  char subject[256] = {};
  X509_NAME_oneline(X509_get_subject_name(x), subject, sizeof subject - 1);
  return absl::StrCat(subject, ", valid ", TimeText(X509_get0_notBefore(x)), " to ",
                      TimeText(X509_get0_notAfter(x)));
}

absl::StatusOr<X509Ptr> LoadCertificate(const std::string& path, const std::string& what) {
  auto pem = ReadFile(path, what);
  if (!pem.ok()) return pem.status();
  BioPtr bio(BIO_new_mem_buf(pem->data(), static_cast<int>(pem->size())));
  X509Ptr x(PEM_read_bio_X509(bio.get(), nullptr, nullptr, nullptr));
  ERR_clear_error();
  if (!x) {
    return absl::InvalidArgumentError(
        absl::StrCat(what, " ", path, " holds no PEM certificate (-----BEGIN CERTIFICATE-----)"));
  }
  return x;
}

// SplitHostPort: "h:p", "[v6]:p" -> host and port; a bare host gets port "".
void SplitHostPort(const std::string& target, std::string& host, std::string& port) {
  std::string t = target;
  if (t.rfind("dns:///", 0) == 0) t = t.substr(7);
  if (t.rfind("ipv4:", 0) == 0 || t.rfind("ipv6:", 0) == 0) t = t.substr(5);
  if (!t.empty() && t[0] == '[') {
    const auto close = t.find(']');
    host = t.substr(1, close == std::string::npos ? std::string::npos : close - 1);
    port = close != std::string::npos && close + 1 < t.size() && t[close + 1] == ':'
               ? t.substr(close + 2)
               : "";
    return;
  }
  const auto colon = t.rfind(':');
  if (colon == std::string::npos || t.find(':') != colon) {  // no port, or a bare IPv6
    host = t;
    port = "";
    return;
  }
  host = t.substr(0, colon);
  port = t.substr(colon + 1);
}

// Connect: a TCP socket to host:port within `timeout`; -1 with `error` set otherwise.
int Connect(const std::string& host, const std::string& port, std::chrono::milliseconds timeout,
            std::string& error) {
  addrinfo hints{};
  hints.ai_socktype = SOCK_STREAM;
  addrinfo* found = nullptr;
  if (int rc = getaddrinfo(host.c_str(), port.c_str(), &hints, &found); rc != 0) {
    error = absl::StrCat("cannot resolve ", host, ": ", gai_strerror(rc));
    return -1;
  }
  int fd = -1;
  for (addrinfo* a = found; a && fd < 0; a = a->ai_next) {
    fd = socket(a->ai_family, a->ai_socktype | SOCK_NONBLOCK, a->ai_protocol);
    if (fd < 0) continue;
    int rc = connect(fd, a->ai_addr, a->ai_addrlen);
    if (rc < 0 && errno == EINPROGRESS) {
      pollfd p{fd, POLLOUT, 0};
      int err = 0;
      socklen_t len = sizeof err;
      if (poll(&p, 1, static_cast<int>(timeout.count())) == 1 &&
          getsockopt(fd, SOL_SOCKET, SO_ERROR, &err, &len) == 0 && err == 0) {
        rc = 0;
      } else {
        errno = err ? err : ETIMEDOUT;
      }
    }
    if (rc < 0) {
      error = absl::StrCat("cannot connect to ", host, ":", port, ": ", std::strerror(errno));
      close(fd);
      fd = -1;
    }
  }
  freeaddrinfo(found);
  if (fd >= 0) {
    timeval tv{static_cast<time_t>(timeout.count() / 1000),
               static_cast<suseconds_t>((timeout.count() % 1000) * 1000)};
    // Blocking from here, with the timeout on every read and write.
    int fl = fcntl(fd, F_GETFL);
    fcntl(fd, F_SETFL, fl & ~O_NONBLOCK);
    setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
    setsockopt(fd, SOL_SOCKET, SO_SNDTIMEO, &tv, sizeof tv);
  }
  return fd;
}

}  // namespace

absl::StatusOr<std::string> ReadFile(const std::string& path, const std::string& what) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    return absl::NotFoundError(
        absl::StrCat("cannot read ", what, " ", path, ": ", std::strerror(errno)));
  }
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

absl::Status WriteSecretFile(const std::string& path, const std::string& text) {
  const int fd = open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0600);
  if (fd < 0 || fchmod(fd, 0600) != 0 ||
      write(fd, text.data(), text.size()) != static_cast<ssize_t>(text.size()) || fsync(fd) != 0) {
    const std::string why = std::strerror(errno);
    if (fd >= 0) close(fd);
    return absl::UnavailableError(absl::StrCat("cannot write ", path, ": ", why));
  }
  if (close(fd) != 0) {
    return absl::UnavailableError(absl::StrCat("cannot write ", path, ": ", std::strerror(errno)));
  }
  return absl::OkStatus();
}

absl::Status CheckCertificate(const std::string& path, const std::string& what,
                              std::chrono::system_clock::time_point now) {
  auto x = LoadCertificate(path, what);
  if (!x.ok()) return x.status();
  std::time_t t = std::chrono::system_clock::to_time_t(now);
  if (X509_cmp_time(X509_get0_notAfter(x->get()), &t) < 0) {
    return absl::FailedPreconditionError(absl::StrCat(what, " ", path, " expired on ",
                                                      TimeText(X509_get0_notAfter(x->get())), " (",
                                                      Describe(x->get()), ")"));
  }
  if (X509_cmp_time(X509_get0_notBefore(x->get()), &t) > 0) {
    return absl::FailedPreconditionError(absl::StrCat(what, " ", path, " is not valid before ",
                                                      TimeText(X509_get0_notBefore(x->get())),
                                                      " (is this host's clock right?)"));
  }
  return absl::OkStatus();
}

absl::Status CheckKeyPair(const std::string& cert_path, const std::string& key_path) {
  auto x = LoadCertificate(cert_path, "certificate");
  if (!x.ok()) return x.status();
  auto pem = ReadFile(key_path, "private key");
  if (!pem.ok()) return pem.status();
  BioPtr bio(BIO_new_mem_buf(pem->data(), static_cast<int>(pem->size())));
  KeyPtr key(PEM_read_bio_PrivateKey(bio.get(), nullptr, nullptr, nullptr));
  ERR_clear_error();
  if (!key) {
    return absl::InvalidArgumentError(
        absl::StrCat("private key ", key_path, " holds no unencrypted PEM private key"));
  }
  if (X509_check_private_key(x->get(), key.get()) != 1) {
    ERR_clear_error();
    return absl::InvalidArgumentError(
        absl::StrCat("private key ", key_path, " is not the key of certificate ", cert_path));
  }
  return absl::OkStatus();
}

absl::Status ProbeTls(const std::string& target, const std::string& ca_path,
                      const std::string& server_name, const std::string& cert_path,
                      const std::string& key_path, std::chrono::milliseconds timeout) {
  std::string host, port, error;
  SplitHostPort(target, host, port);
  if (port.empty()) port = "443";
  const int fd = Connect(host, port, timeout, error);
  if (fd < 0) return absl::UnavailableError(error);
  CtxPtr ctx(SSL_CTX_new(TLS_client_method()));
  SSL_CTX_set_verify(ctx.get(), SSL_VERIFY_NONE, nullptr);  // the result is read below
  if (SSL_CTX_load_verify_locations(ctx.get(), ca_path.c_str(), nullptr) != 1) {
    close(fd);
    return absl::InvalidArgumentError(
        absl::StrCat("CA file ", ca_path, " holds no usable certificate: ", OpenSslError()));
  }
  if (!cert_path.empty() &&
      (SSL_CTX_use_certificate_chain_file(ctx.get(), cert_path.c_str()) != 1 ||
       SSL_CTX_use_PrivateKey_file(ctx.get(), key_path.c_str(), SSL_FILETYPE_PEM) != 1)) {
    close(fd);
    return absl::InvalidArgumentError(
        absl::StrCat("cannot use the client certificate ", cert_path, ": ", OpenSslError()));
  }
  SSL_CTX_set_alpn_protos(ctx.get(), reinterpret_cast<const unsigned char*>("\x02h2"), 3);
  SslPtr ssl(SSL_new(ctx.get()));
  SSL_set_fd(ssl.get(), fd);
  const std::string name = server_name.empty() ? host : server_name;
  X509_VERIFY_PARAM* param = SSL_get0_param(ssl.get());
  if (X509_VERIFY_PARAM_set1_ip_asc(param, name.c_str()) != 1) {
    ERR_clear_error();
    X509_VERIFY_PARAM_set1_host(param, name.c_str(), 0);
    SSL_set_tlsext_host_name(ssl.get(), name.c_str());
  }
  absl::Status result = absl::OkStatus();
  if (SSL_connect(ssl.get()) != 1) {
    const std::string why = OpenSslError();
    result = absl::UnavailableError(
        why.empty() ? absl::StrCat(target, " does not speak TLS (is it a plaintext server?)")
                    : absl::StrCat("TLS handshake with ", target, " failed: ", why,
                                   why.find("certificate required") != std::string::npos ||
                                           why.find("handshake failure") != std::string::npos
                                       ? " (the server requires a client certificate it trusts: "
                                         "give --tls-cert and --tls-key)"
                                       : ""));
  } else if (const long v = SSL_get_verify_result(ssl.get()); v != X509_V_OK) {
    X509Ptr peer(SSL_get1_peer_certificate(ssl.get()));
    result = absl::UnavailableError(absl::StrCat(
        "the certificate of ", target, " is not trusted by ", ca_path, ": ",
        X509_verify_cert_error_string(v), peer ? absl::StrCat(" (", Describe(peer.get()), ")") : "",
        v == X509_V_ERR_HOSTNAME_MISMATCH || v == X509_V_ERR_IP_ADDRESS_MISMATCH
            ? absl::StrCat("; it does not name ", name,
                           " (give the name it has with --tls-server-name)")
            : ""));
  } else {
    // TLS 1.3 sends a refusal of our certificate after the handshake: read once to see it.
    char byte;
    if (SSL_peek(ssl.get(), &byte, 1) <= 0) {
      const std::string why = OpenSslError();
      if (!why.empty()) {
        result = absl::UnavailableError(absl::StrCat(
            "the server at ", target, " refused this client: ", why,
            cert_path.empty() ? " (it requires a client certificate: give --tls-cert and "
                                "--tls-key)"
                              : " (is the client certificate signed by a CA the server trusts?)"));
      }
    }
  }
  SSL_shutdown(ssl.get());
  close(fd);
  return result;
}

bool SpeaksTls(const std::string& target, std::chrono::milliseconds timeout) {
  std::string host, port, error;
  SplitHostPort(target, host, port);
  const int fd = Connect(host, port.empty() ? "443" : port, timeout, error);
  if (fd < 0) return false;
  CtxPtr ctx(SSL_CTX_new(TLS_client_method()));
  SSL_CTX_set_verify(ctx.get(), SSL_VERIFY_NONE, nullptr);
  SslPtr ssl(SSL_new(ctx.get()));
  SSL_set_fd(ssl.get(), fd);
  const bool tls = SSL_connect(ssl.get()) == 1;
  ERR_clear_error();
  close(fd);
  return tls;
}

bool IsLoopback(const std::string& target) {
  if (target.rfind("unix:", 0) == 0 || target.rfind("unix-abstract:", 0) == 0) return true;
  std::string host, port;
  SplitHostPort(target, host, port);
  return host == "localhost" || host == "::1" || host.rfind("127.", 0) == 0;
}

}  // namespace oldex::net
