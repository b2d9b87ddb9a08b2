// The scheme registry behind OpenFrameSource / OpenImuSource. Backends add
// themselves through a registrar object at namespace scope in their own file,
// so this file names none of them. The tables are function-local statics:
// registrars in other files run during static initialisation, in an order the
// language leaves open, and a local static is built on first use whatever that
// order is.
#include <algorithm>
#include <map>

#include "vloc/platform.hpp"

namespace vloc {
namespace platform {
namespace {

std::map<std::string, FrameBackend>& FrameBackends() {
  static std::map<std::string, FrameBackend> backends;
  return backends;
}

std::map<std::string, ImuBackend>& ImuBackends() {
  static std::map<std::string, ImuBackend> backends;
  return backends;
}

template <typename Backend>
std::vector<std::string> Schemes(const std::map<std::string, Backend>& backends) {
  std::vector<std::string> names;
  for (const auto& b : backends) names.push_back(b.first);
  return names;  // std::map: sorted
}

std::string Join(const std::vector<std::string>& names) {
  std::string s;
  for (const std::string& n : names) s += (s.empty() ? "" : ", ") + n + ":";
  return s.empty() ? "none" : s;
}

// Splits "scheme:location"; a scheme is lower-case letters, digits, '-' or '_'.
bool SplitUri(const std::string& uri, std::string* scheme, std::string* location) {
  const size_t colon = uri.find(':');
  if (colon == std::string::npos || colon == 0) return false;
  for (size_t i = 0; i < colon; ++i) {
    const char c = uri[i];
    if (!((c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '-' || c == '_')) return false;
  }
  *scheme = uri.substr(0, colon);
  *location = uri.substr(colon + 1);
  return true;
}

// The part both kinds of source share: find the backend, create, open.
template <typename Backend, typename Options, typename SourceT>
Status Open(const std::map<std::string, Backend>& backends, const char* what,
            const std::string& uri, const Options& options, std::unique_ptr<SourceT>* out) {
  out->reset();
  std::string scheme, location;
  const std::string known = Join(Schemes(backends));
  if (!SplitUri(uri, &scheme, &location)) {
    return {VLOC_ERROR_INVALID_ARGUMENT, std::string(what) + " '" + uri +
                                             "' has no scheme; write SCHEME:LOCATION with a "
                                             "scheme this build has: " + known};
  }
  const auto it = backends.find(scheme);
  if (it == backends.end()) {
    return {VLOC_ERROR_INVALID_ARGUMENT, std::string(what) + " '" + uri + "': unknown scheme '" +
                                             scheme + ":'; this build has " + known};
  }
  std::unique_ptr<SourceT> source;
  Status st = it->second.create(location, options, &source);
  if (!st.ok()) return st;
  if (!source) return {VLOC_ERROR_INTERNAL, "the " + scheme + ": backend made no source"};
  st = source->Open();
  if (!st.ok()) return st;
  *out = std::move(source);
  return Status::Ok();
}

}  // namespace

FrameBackendRegistrar::FrameBackendRegistrar(const FrameBackend& backend) {
  FrameBackends().emplace(backend.scheme, backend);
}

ImuBackendRegistrar::ImuBackendRegistrar(const ImuBackend& backend) {
  ImuBackends().emplace(backend.scheme, backend);
}

Status OpenFrameSource(const std::string& uri, const SourceOptions& options,
                       std::unique_ptr<FrameSource>* out) {
  return Open(FrameBackends(), "frame source", uri, options, out);
}

Status OpenImuSource(const std::string& uri, const ImuOptions& options,
                     std::unique_ptr<ImuSource>* out) {
  return Open(ImuBackends(), "IMU source", uri, options, out);
}

std::vector<std::string> FrameSourceSchemes() { return Schemes(FrameBackends()); }
std::vector<std::string> ImuSourceSchemes() { return Schemes(ImuBackends()); }

std::vector<DeviceInfo> ListFrameDevices() {
  std::vector<DeviceInfo> all;
  for (const auto& b : FrameBackends()) {
    if (!b.second.list) continue;
    const std::vector<DeviceInfo> d = b.second.list();
    all.insert(all.end(), d.begin(), d.end());
  }
  return all;
}

std::vector<DeviceInfo> ListImuDevices(const ImuOptions& options) {
  std::vector<DeviceInfo> all;
  for (const auto& b : ImuBackends()) {
    if (!b.second.list) continue;
    const std::vector<DeviceInfo> d = b.second.list(options);
    all.insert(all.end(), d.begin(), d.end());
  }
  return all;
}

std::string DescribeSchemes() {
  std::string s;
  auto add = [&s](const char* kind, const std::string& scheme, const char* summary) {
    s += std::string(kind) + " " + scheme + ":  " + summary + "\n";
  };
  for (const auto& b : FrameBackends()) add("frames", b.first, b.second.summary);
  for (const auto& b : ImuBackends()) add("imu   ", b.first, b.second.summary);
  return s;
}

}  // namespace platform
}  // namespace vloc
