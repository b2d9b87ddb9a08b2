// localize_server's TLS (OpenSSL), for HTTPS: the server's certificate and key,
// and the handshake on an accepted socket within a deadline. httplib still
// parses the requests; the connection's stream (localize_server.cc) reads and
// writes through the session this returns, so the server's own deadlines on
// headers and bodies hold over TLS as over plain TCP. (httplib's SSLServer
// would replace the connection loop those deadlines live in.)
#pragma once

#include <openssl/ssl.h>

#include <atomic>
#include <chrono>
#include <string>

namespace vloc_server {

class TlsContext {
 public:
  TlsContext() = default;
  ~TlsContext();
  TlsContext(const TlsContext&) = delete;
  TlsContext& operator=(const TlsContext&) = delete;

  // A PEM certificate (chain) and its PEM private key. TLS 1.2 or newer.
  // False with a message naming the file and OpenSSL's reason.
  bool Load(const std::string& cert_file, const std::string& key_file, std::string* error);

  enum class Handshake { kDone, kFailed, kPlainHttp };
  // Makes `sock` non-blocking and runs the server side of the handshake until
  // `deadline` (or `stopping`). kDone: *ssl is the session, to be passed to
  // Close. kPlainHttp: the client spoke plain HTTP to this port (the caller
  // may answer it in plain text); kFailed: anything else, *why says what.
  // *ssl is nullptr unless kDone.
  Handshake Accept(int sock, std::chrono::steady_clock::time_point deadline,
                   const std::atomic<bool>& stopping, SSL** ssl, std::string* why) const;

  // Sends close_notify (once, without waiting) and frees the session.
  static void Close(SSL* ssl);

 private:
  SSL_CTX* ctx_ = nullptr;
};

// Waits until `sock` has `events` (POLLIN or POLLOUT) or `until` passes or
// `stopping` (nullptr: none) is set, in slices of 50 ms, so that a stopping
// server notices at once. False unless the events came; a socket in error,
// or hung up when writing is asked for, is false too. Every wait of the
// server's connections, plain or TLS, is this one.
bool WaitForSocket(int sock, short events, std::chrono::steady_clock::time_point until,
                   const std::atomic<bool>* stopping);

// OpenSSL's queued errors as one line ("" if none); clears the queue.
std::string OpenSslErrors();

}  // namespace vloc_server
