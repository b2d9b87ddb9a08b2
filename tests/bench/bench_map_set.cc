// bench_map_set: what each map of a localizer on several maps costs in
// resident memory (issue 13, part 2: memory grows only with the maps a query
// touches). Opens the maps, makes one vloc_localizer_create_multi localizer,
// localises the first map's queries with a hint that keeps them to that map
// (only = 1), then the same queries searched in every map, and prints, for
// each map, the resident pages of its file mapping (the Rss of its lines in
// /proc/self/smaps) after each step, and the process's VmRSS.
//
//   bench_map_set --map A.vloc --map B.vloc [--map ...] --kapture A_QUERY_DIR [--queries N]
//
// The first map's queries are the ones localised. Creation warms up on the
// first map, so the others stay untouched until a query searches them.
#include <opencv2/core.hpp>

#include <cctype>
#include <climits>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "mapping/api_glue.h"
#include "mapping/kapture.h"
#include "mapping/photo.h"
#include "tool_main.h"
#include "util/memory.h"
#include "vloc/vloc.h"

namespace vloc {
namespace {

struct Args {
  std::vector<std::string> maps;
  std::string kapture;
  unsigned queries = 8;
};

// Resident KB of the mappings of `path` (its realpath), from /proc/self/smaps.
long MappedRssKb(const std::string& path) {
  char real[PATH_MAX];
  if (realpath(path.c_str(), real) == nullptr) return -1;
  std::ifstream f("/proc/self/smaps");
  std::string line;
  bool in_file = false;
  long kb = 0;
  while (std::getline(f, line)) {
    // A mapping's header line: "start-end perms offset dev inode [path]".
    if (!line.empty() && std::isxdigit(static_cast<unsigned char>(line[0])) &&
        line.find('-') != std::string::npos && line.find(':') > line.find(' ')) {
      const size_t slash = line.find('/');
      in_file = slash != std::string::npos && line.compare(slash, std::string::npos, real) == 0;
      continue;
    }
    if (in_file && line.compare(0, 4, "Rss:") == 0) kb += std::atol(line.c_str() + 4);
  }
  return kb;
}

int Run(const Args& args) {
  if (args.maps.size() < 2) return tools::Fail("give two --map at least");
  const std::string qdir = ResolveKaptureSplit(args.kapture, "query");
  ImageDataset ds;
  const Status st = ReadKapture(qdir, false, &ds);
  if (!st.ok()) return tools::Fail(st.message);
  struct Query {
    cv::Mat bgr;
    vloc_camera camera;
    bool has_gravity = false;
    vloc_gravity gravity{};
  };
  std::vector<Query> queries;
  for (const PosedImage& im : ds.images) {
    if (queries.size() >= args.queries) break;
    Query q;
    q.bgr = ReadImagePixels(im.path);
    if (q.bgr.empty()) return tools::Fail("cannot read " + im.path);
    q.camera = ToVlocCamera(im.camera);
    const auto g = ds.accelerometer.find(im.timestamp);
    if (g != ds.accelerometer.end()) {
      q.gravity = ToVlocGravity(g->second);
      q.has_gravity = true;
    }
    queries.push_back(q);
  }
  if (queries.empty()) return tools::Fail("no query images in " + qdir);

  const long rss0 = long(ResidentKb());
  std::vector<vloc_map*> maps;
  char msg[256];
  for (const std::string& p : args.maps) {
    vloc_map* m = nullptr;
    if (vloc_map_open(p.c_str(), &m, msg, sizeof msg) != VLOC_OK) return tools::Fail(p + ": " + msg);
    maps.push_back(m);
  }
  struct Row {
    const char* step;
    std::vector<long> kb;
    long vm_rss;
  };
  std::vector<Row> rows;
  auto snapshot = [&](const char* step) {
    Row r{step, {}, long(ResidentKb()) - rss0};
    for (const std::string& p : args.maps) r.kb.push_back(MappedRssKb(p));
    rows.push_back(r);
  };
  snapshot("maps opened");
  vloc_localizer* loc = nullptr;
  if (vloc_localizer_create_multi(maps.data(), uint32_t(maps.size()), nullptr, &loc, msg, sizeof msg) !=
      VLOC_OK) {
    return tools::Fail(std::string("vloc_localizer_create_multi: ") + msg);
  }
  snapshot("localizer created");
  int localised[2] = {0, 0};
  for (int pass = 0; pass < 2; ++pass) {
    vloc_map_hint hint{sizeof(vloc_map_hint), 0, 1};
    for (const Query& q : queries) {
      const vloc_image vi = ToVlocImage(q.bgr);
      vloc_result r{};
      r.struct_size = sizeof r;
      const vloc_status s = vloc_localize_with_hint(loc, &vi, &q.camera, q.has_gravity ? &q.gravity : nullptr,
                                                    pass == 0 ? &hint : nullptr, &r);
      if (s == VLOC_OK) ++localised[pass];
    }
    snapshot(pass == 0 ? "queries, hint: map 0 only" : "queries, every map");
  }
  std::printf("bench_map_set: %zu maps, %zu queries of %s (localised: %d with the hint, %d without)\n",
              maps.size(), queries.size(), qdir.c_str(), localised[0], localised[1]);
  std::printf("resident KB of each map's file mapping (/proc/self/smaps), and VmRSS above the start\n\n");
  std::printf("%-28s", "step");
  for (size_t i = 0; i < maps.size(); ++i) {
    std::error_code ec;
    const uintmax_t bytes = std::filesystem::file_size(args.maps[i], ec);
    char head[48];
    std::snprintf(head, sizeof head, "map %zu (%.1f MB)", i, ec ? 0.0 : double(bytes) / 1e6);
    std::printf(" %18s", head);
  }
  std::printf(" %12s\n", "VmRSS KB");
  for (const Row& r : rows) {
    std::printf("%-28s", r.step);
    for (long kb : r.kb) std::printf(" %18ld", kb);
    std::printf(" %12ld\n", r.vm_rss);
  }
  for (size_t i = 0; i < maps.size(); ++i) std::printf("map %zu: %s\n", i, args.maps[i].c_str());
  vloc_localizer_destroy(loc);
  for (vloc_map* m : maps) vloc_map_close(m);
  return 0;
}

}  // namespace
}  // namespace vloc

int main(int argc, char** argv) {
  CLI::App app("Resident memory of each map of a localizer on several maps: after open, creation, "
               "queries kept to the first map by a hint, and queries searched in every map.",
               "bench_map_set");
  vloc::tools::ConfigureApp(&app);
  vloc::Args a;
  app.add_option("--map", a.maps, "A .vloc map (repeat; the first map's queries are localised)")->required();
  app.add_option("--kapture", a.kapture, "kapture query folder of the first map")->required();
  app.add_option("--queries", a.queries, "At most this many queries")->check(CLI::Range(1u, 100000u));
  return vloc::tools::RunMain(&app, argc, argv, [&] { return vloc::Run(a); });
}
