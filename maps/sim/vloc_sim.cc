// vloc-sim: writes a deterministic synthetic shopping-mall dataset (kapture
// 1.1 mapping and query splits with ground truth and depth maps), for demos,
// tests and scale benchmarks.
#include <cstdio>
#include <cstdlib>
#include <string>

#include "sim/sim.h"
#include "tool_main.h"

namespace vloc {
namespace {

using tools::Fail;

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

// "WxH" as a CLI11 validator.
const CLI::Validator kSize(
    [](std::string& v) -> std::string {
      int w, h;
      return ParseSize(v, &w, &h) ? std::string() : "takes WxH, e.g. 640x480, not '" + v + "'";
    },
    "WxH");

int Run(int argc, char** argv) {
  CLI::App app(
      "Writes a deterministic synthetic shopping mall (kapture 1.1 mapping and query splits with "
      "ground truth and depth maps) for demos, tests and scale benchmarks. Same seed, same bytes.",
      "vloc-sim");
  tools::ConfigureApp(&app);
  sim::SimOptions o;  // its defaults are the documented ones
  bool no_depth = false;
  std::string image_size, query_size;
  app.add_option("--out", o.out_dir, "Output folder")->required();
  app.add_option("--seed", o.seed, "World, walk and queries");
  CLI::Option* n = app.add_option("--mapping-images", o.mapping_images,
                                  "Database images, exact; the mall grows with N (a straight "
                                  "corridor, then a grid: ~10000 images is a 7x7 grid)")
                       ->check(tools::IntRange(1, 1000000));
  app.add_option("--size", o.mapping_images, "Same as --mapping-images")
      ->check(tools::IntRange(1, 1000000))
      ->excludes(n);
  app.add_option("--queries", o.queries, "Phone query images")->check(tools::IntRange(0, 1000000));
  app.add_option("--hard-frames", o.hard_frames,
                 "Also write query_hard/: frames with motion blur, dark and noisy, or mostly one "
                 "textureless wall, floor or shutter (query/ is unchanged)")
      ->check(tools::IntRange(0, 1000000));
  app.add_option("--sequence-frames", o.sequence_frames,
                 "Also write query_seq/: a 30 fps phone sequence of N frames along the mapping "
                 "walk, with VIO odometry and one kidnap (mapping/ and query/ are unchanged)")
      ->check(tools::IntRange(0, 1000000));
  std::string sequence_size;
  app.add_option("--sequence-size", sequence_size, "Sequence camera, landscape (default 1280x720)")
      ->check(kSize);
  app.add_flag("--sequence-portrait", o.sequence_portrait, "Hold the sequence's phone upright");
  app.add_option("--sequence-seed", o.sequence_seed, "The sequence's own seed (default: --seed)");
  app.add_option("--floors", o.floors, "A second level with a void and railings: 2")
      ->check(CLI::IsMember({1, 2}));
  app.add_option("--image-size", image_size, "Mapping camera (default 640x480)")->check(kSize);
  app.add_option("--focal", o.map_focal, "Mapping focal length in pixels (default 500 at 640 wide)")
      ->check(tools::NonNegativeReal());
  app.add_option("--query-size", query_size,
                 "Query camera, landscape; portrait shots swap it (default 1152x864)")
      ->check(kSize);
  app.add_option("--query-focal", o.query_focal, "Query focal length (default 0.8 x the longer side)")
      ->check(tools::NonNegativeReal());
  app.add_option("--spacing", o.spacing, "Metres between rig frames")->check(tools::RealRange(0.1, 0.5));
  app.add_option("--threads", o.threads, "Images rendered in parallel (0: all cores)")
      ->check(tools::IntRange(0, 1024));
  app.add_flag("--no-depth", no_depth, "Skip the depth maps");
  app.add_flag("--panoramas", o.panoramas,
               "Map from equirectangular panoramas (kapture camera EQUIRECTANGULAR): a levelled "
               "tripod at 1.6 m every 2 to 3 m along the mapping walk instead of the backpack's "
               "images (no depth maps); the queries are the same as without it");
  app.add_option("--look-alike", o.look_alike,
                 "Repeat one chain store's whole front (sign, window displays, poster, door) at "
                 "this many places, and aim every other query at one of them")
      ->check(tools::IntRange(0, 64));
  app.add_option("--panorama-width", o.panorama_width,
                 "Panorama width in pixels, a multiple of 6 (height: half of it)")
      ->check(tools::IntRange(96, 8192));
  app.add_flag("--quiet", o.quiet, "No progress on stderr");
  return tools::RunMain(&app, argc, argv, [&] {
  o.depth = !no_depth;
  if (!image_size.empty()) ParseSize(image_size, &o.map_width, &o.map_height);
  if (!query_size.empty()) ParseSize(query_size, &o.query_width, &o.query_height);
  if (!sequence_size.empty()) ParseSize(sequence_size, &o.sequence_width, &o.sequence_height);
  sim::SimReport r;
  const Status st = sim::Generate(o, &r);
  if (!st.ok()) return Fail(st.message);
  std::printf("vloc-sim: wrote %s (seed %llu)\n", o.out_dir.c_str(),
              static_cast<unsigned long long>(o.seed));
  std::printf("  world      %s\n", r.world.c_str());
  if (o.panoramas) {
    std::printf("  mapping    %d panoramas (%dx%d, a tripod every 2 to 3 m of the %d rig frames' "
                "route), walk route %.1f m\n",
                r.panoramas, o.panorama_width, o.panorama_width / 2, r.rig_frames, r.walk_m);
  } else {
    std::printf("  mapping    %d images (%d rig frames x 2 cameras, %dx%d), walk route %.1f m\n",
                r.mapping_images, r.rig_frames, o.map_width, o.map_height, r.walk_m);
  }
  const sim::PinholeCamera qc = sim::QueryCamera(o, false);
  std::printf(
      "  query      %d images (%dx%d and %dx%d): %d head-on, %d oblique, %d free, %d with people\n",
      r.queries, qc.width, qc.height, qc.height, qc.width, r.head_on, r.oblique, r.free_view,
      r.occluded);
  if (r.hard_frames > 0) {
    std::printf("  hard       %d images in query_hard/:", r.hard_frames);
    for (int k = 0; k < sim::kNumHardKinds; ++k)
      std::printf("%s %d %s", k ? "," : "", r.hard_per_kind[k],
                  sim::HardKindName(sim::HardKind(k)));
    std::printf("\n");
  }
  if (r.sequence_frames > 0) {
    const sim::PinholeCamera sc = sim::SequenceCamera(o);
    std::printf("  sequence   %d frames in query_seq/ (%dx%d, 30 fps, %.1f s), %.1f m walked, %d "
                "dark, %d blur, ",
                r.sequence_frames, sc.width, sc.height, r.sequence_duration_s, r.sequence_path_m,
                r.sequence_dark, r.sequence_blur);
    if (r.sequence_kidnap >= 0)
      std::printf("kidnap at frame %d (%.1f m jump)", r.sequence_kidnap, r.sequence_jump_m);
    else
      std::printf("no kidnap");
    std::printf(
        "; mapped fraction min %.2f, median %.2f (%d frames turned); %.1f ms render per frame; "
        "planning %.2f s, rendering %.2f s\n",
        r.sequence_min_mapped, r.sequence_median_mapped, r.sequence_adjusted,
        r.render_ms_sequence, r.sequence_plan_s, r.sequence_s);
  }
  std::printf("  textures   %zu generated\n", r.textures);
  std::printf(
      "  render     %.1f ms per mapping image, %.1f ms per query (CPU time, one core each)\n",
      r.render_ms_mapping, r.render_ms_query);
  std::printf(
      "  time       world %.2f s, query planning %.2f s, mapping %.2f s, queries %.2f s, total "
      "%.2f s\n",
      r.world_s, r.plan_s, r.mapping_s, r.query_s, r.total_s);
  return 0;
  });
}

}  // namespace
}  // namespace vloc

int main(int argc, char** argv) { return vloc::Run(argc, argv); }
