#include "tls.h"

#include <fcntl.h>
#include <openssl/err.h>
#include <poll.h>

#include <algorithm>
#include <cerrno>

namespace vloc_server {

std::string OpenSslErrors() {
  std::string all;
  while (const unsigned long e = ERR_get_error()) {
    char buf[256];
    ERR_error_string_n(e, buf, sizeof(buf));
    if (!all.empty()) all += "; ";
    all += buf;
  }
  return all;
}

TlsContext::~TlsContext() { SSL_CTX_free(ctx_); }

bool TlsContext::Load(const std::string& cert_file, const std::string& key_file,
                      std::string* error) {
  ERR_clear_error();
  SSL_CTX_free(ctx_);
  ctx_ = SSL_CTX_new(TLS_server_method());
  if (ctx_ == nullptr) {
    *error = "cannot make a TLS context: " + OpenSslErrors();
    return false;
  }
  SSL_CTX_set_min_proto_version(ctx_, TLS1_2_VERSION);
  // Partial writes: the stream's write loop sends what went and waits for the rest.
  SSL_CTX_set_mode(ctx_, SSL_MODE_ENABLE_PARTIAL_WRITE | SSL_MODE_ACCEPT_MOVING_WRITE_BUFFER);
  if (SSL_CTX_use_certificate_chain_file(ctx_, cert_file.c_str()) != 1) {
    *error = "--cert " + cert_file + ": cannot read a PEM certificate (" + OpenSslErrors() +
             "); make one with: openssl req -x509 -newkey rsa:2048 -nodes -subj /CN=localhost "
             "-keyout key.pem -out cert.pem";
    return false;
  }
  if (SSL_CTX_use_PrivateKey_file(ctx_, key_file.c_str(), SSL_FILETYPE_PEM) != 1) {
    *error = "--key " + key_file + ": cannot read a PEM private key (" + OpenSslErrors() + ")";
    return false;
  }
  if (SSL_CTX_check_private_key(ctx_) != 1) {
    *error = "--key " + key_file + " is not the key of --cert " + cert_file + " (" +
             OpenSslErrors() + ")";
    return false;
  }
  return true;
}

bool WaitForSocket(int sock, short events, std::chrono::steady_clock::time_point until,
                   const std::atomic<bool>* stopping) {
  for (;;) {
    if (stopping != nullptr && *stopping) return false;
    const auto now = std::chrono::steady_clock::now();
    if (now >= until) return false;
    const int ms = int(std::min<int64_t>(
        50, std::chrono::duration_cast<std::chrono::milliseconds>(until - now).count() + 1));
    pollfd p{sock, events, 0};
    const int n = ::poll(&p, 1, ms);
    if (n > 0) {
      const short bad = short(POLLERR | POLLNVAL | ((events & POLLOUT) ? POLLHUP : 0));
      return (p.revents & bad) == 0;
    }
    if (n < 0 && errno != EINTR) return false;
  }
}

TlsContext::Handshake TlsContext::Accept(int sock, std::chrono::steady_clock::time_point deadline,
                                         const std::atomic<bool>& stopping, SSL** out,
                                         std::string* why) const {
  *out = nullptr;
  const int flags = ::fcntl(sock, F_GETFL, 0);
  if (flags < 0 || ::fcntl(sock, F_SETFL, flags | O_NONBLOCK) < 0) {
    *why = "cannot make the socket non-blocking";
    return Handshake::kFailed;
  }
  ERR_clear_error();
  SSL* ssl = SSL_new(ctx_);
  if (ssl == nullptr || SSL_set_fd(ssl, sock) != 1) {
    SSL_free(ssl);
    *why = "cannot make a TLS session: " + OpenSslErrors();
    return Handshake::kFailed;
  }
  for (;;) {
    const int r = SSL_accept(ssl);
    if (r == 1) {
      *out = ssl;
      return Handshake::kDone;
    }
    const int e = SSL_get_error(ssl, r);
    const short events = e == SSL_ERROR_WANT_READ ? POLLIN : e == SSL_ERROR_WANT_WRITE ? POLLOUT : 0;
    if (events != 0) {
      if (WaitForSocket(sock, events, deadline, &stopping)) continue;
      *why = stopping ? "the server is stopping" : "the TLS handshake did not finish in time";
      SSL_free(ssl);
      return Handshake::kFailed;
    }
    const unsigned long first = ERR_peek_error();
    const bool plain_http = ERR_GET_LIB(first) == ERR_LIB_SSL &&
                            ERR_GET_REASON(first) == SSL_R_HTTP_REQUEST;
    *why = OpenSslErrors();
    if (why->empty()) why->assign("the client closed the connection during the TLS handshake");
    SSL_free(ssl);
    return plain_http ? Handshake::kPlainHttp : Handshake::kFailed;
  }
}

void TlsContext::Close(SSL* ssl) {
  if (ssl == nullptr) return;
  ERR_clear_error();
  (void)SSL_shutdown(ssl);  // close_notify, not waiting for the client's
  ERR_clear_error();
  SSL_free(ssl);
}

}  // namespace vloc_server
