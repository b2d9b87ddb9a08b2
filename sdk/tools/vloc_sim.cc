// vloc-sim: writes a deterministic synthetic shopping-mall dataset (kapture
// 1.1 mapping and query splits with ground truth and depth maps), for demos,
// tests and scale benchmarks.
#include <cstdio>
#include <cstdlib>
#include <string>

#include "sim/sim.h"
#include "tooling/args.h"

namespace vloc {
namespace {

const char* kUsage =
    "usage: vloc-sim --out DIR [options]\n"
    "  --seed S              world, walk and queries (default 1); same seed, same bytes\n"
    "  --mapping-images N    database images, exact (default 60); the mall grows with N\n"
    "                        (a straight corridor, then a grid: ~10000 images is a 7x7 grid)\n"
    "  --size N              same as --mapping-images\n"
    "  --queries N           phone query images (default 12)\n"
    "  --floors 1|2          second level with a void and railings (default 1)\n"
    "  --image-size WxH      mapping camera (default 640x480)\n"
    "  --focal F             mapping focal length in pixels (default 500 at 640 wide)\n"
    "  --query-size WxH      query camera, landscape; portrait shots swap it (default 1152x864)\n"
    "  --query-focal F       query focal length (default 0.8 x the longer side)\n"
    "  --spacing M           metres between rig frames, 0.1 to 0.5 (default 0.4)\n"
    "  --threads N           images rendered in parallel (default 1; 0 = all cores)\n"
    "  --no-depth            skip the depth maps\n"
    "  --quiet               no progress on stderr\n";

int Fail(const std::string& msg) {
  std::fprintf(stderr, "vloc-sim: %s\n", msg.c_str());
  return 1;
}

bool ParseSize(const std::string& s, int* w, int* h) {
  const size_t x = s.find_first_of("xX");
  if (x == std::string::npos) return false;
  char* end = nullptr;
  const long a = std::strtol(s.c_str(), &end, 10);
  if (end != s.c_str() + x) return false;
  const long b = std::strtol(s.c_str() + x + 1, &end, 10);
  if (*end != '\0' || a <= 0 || b <= 0 || a > 100000 || b > 100000) return false;
  *w = int(a);
  *h = int(b);
  return true;
}

int Run(int argc, char** argv) {
  Args args(argc, argv, 1,
            {"--out", "--seed", "--mapping-images", "--size", "--queries", "--floors",
             "--image-size", "--focal", "--query-size", "--query-focal", "--spacing", "--threads"},
            {"--no-depth", "--quiet", "--help"});
  if (!args.ok()) return Fail(args.error() + "\n" + kUsage);
  if (args.Has("--help")) {
    std::fputs(kUsage, stdout);
    return 0;
  }
  if (!args.positional().empty())
    return Fail("unexpected argument '" + args.positional()[0] + "'\n" + kUsage);
  if (!args.Has("--out")) return Fail(std::string("--out DIR is required\n") + kUsage);
  if (args.Has("--mapping-images") && args.Has("--size"))
    return Fail("give --mapping-images or --size, not both");
  sim::SimOptions o;
  o.out_dir = args.Get("--out");
  o.seed = args.GetUint("--seed", 1);
  o.mapping_images = int(args.GetUint(args.Has("--size") ? "--size" : "--mapping-images", 60));
  o.queries = int(args.GetUint("--queries", 12));
  o.floors = int(args.GetUint("--floors", 1));
  o.map_focal = args.GetDouble("--focal", 0);
  o.query_focal = args.GetDouble("--query-focal", 0);
  o.spacing = args.GetDouble("--spacing", 0.4);
  o.threads = unsigned(args.GetUint("--threads", 1));
  o.depth = !args.Has("--no-depth");
  o.quiet = args.Has("--quiet");
  if (!args.ok()) return Fail(args.error());
  if (args.Has("--image-size") &&
      !ParseSize(args.Get("--image-size"), &o.map_width, &o.map_height)) {
    return Fail("--image-size takes WxH, e.g. 640x480");
  }
  if (args.Has("--query-size") &&
      !ParseSize(args.Get("--query-size"), &o.query_width, &o.query_height)) {
    return Fail("--query-size takes WxH, e.g. 1152x864");
  }
  if (o.mapping_images < 1) return Fail("--mapping-images must be at least 1");
  if (o.floors != 1 && o.floors != 2) return Fail("--floors must be 1 or 2");
  if (o.map_focal < 0 || o.query_focal < 0) return Fail("focal lengths must be positive");

  sim::SimReport r;
  const Status st = sim::Generate(o, &r);
  if (!st.ok()) return Fail(st.message);
  std::printf("vloc-sim: wrote %s (seed %llu)\n", o.out_dir.c_str(),
              static_cast<unsigned long long>(o.seed));
  std::printf("  world      %s\n", r.world.c_str());
  std::printf("  mapping    %d images (%d rig frames x 2 cameras, %dx%d), walk route %.1f m\n",
              r.mapping_images, r.rig_frames, o.map_width, o.map_height, r.walk_m);
  const sim::PinholeCamera qc = sim::QueryCamera(o, false);
  std::printf(
      "  query      %d images (%dx%d and %dx%d): %d head-on, %d oblique, %d free, %d with people\n",
      r.queries, qc.width, qc.height, qc.height, qc.width, r.head_on, r.oblique, r.free_view,
      r.occluded);
  std::printf("  textures   %zu generated\n", r.textures);
  std::printf(
      "  render     %.1f ms per mapping image, %.1f ms per query (CPU time, one core each)\n",
      r.render_ms_mapping, r.render_ms_query);
  std::printf(
      "  time       world %.2f s, query planning %.2f s, mapping %.2f s, queries %.2f s, total "
      "%.2f s\n",
      r.world_s, r.plan_s, r.mapping_s, r.query_s, r.total_s);
  return 0;
}

}  // namespace
}  // namespace vloc

int main(int argc, char** argv) { return vloc::Run(argc, argv); }
