// Procedural textures of the synthetic mall (vloc-sim): a texture is described
// by a small TextureSpec (kind, seed, size, text) and generated on demand,
// deterministically, by GenerateTexture; TextureCache keeps the generated ones
// (with their mip pyramids) under a memory budget. Evicting and regenerating a
// texture gives the same pixels, so the cache never changes what is rendered.
//
// Randomness: std::mt19937_64 with integers drawn by modulo and reals built from
// the top 53 bits, never the std:: distributions, whose output is
// implementation-defined: the same seed gives the same world on every platform.
#ifndef VLOC_SIM_TEXTURE_H_
#define VLOC_SIM_TEXTURE_H_

#include <cstddef>
#include <cstdint>
#include <list>
#include <memory>
#include <mutex>
#include <random>
#include <string>
#include <unordered_map>
#include <vector>

#include <opencv2/core.hpp>

namespace vloc {
namespace sim {

// Deterministic random numbers (see the header comment).
class Rng {
 public:
  explicit Rng(uint64_t seed) : engine_(seed) {}
  uint64_t Next() { return engine_(); }
  // [0, 1) with 53 random bits.
  double Uniform() { return double(engine_() >> 11) * (1.0 / 9007199254740992.0); }
  double Uniform(double lo, double hi) { return lo + (hi - lo) * Uniform(); }
  // [0, n) by modulo (n > 0).
  int Int(int n) { return n <= 1 ? 0 : int(engine_() % uint64_t(n)); }
  // [lo, hi], inclusive.
  int Int(int lo, int hi) { return lo + Int(hi - lo + 1); }
  bool Chance(double p) { return Uniform() < p; }
  // Standard normal by Box-Muller on our own uniforms.
  double Normal();
  template <typename T>
  const T& Pick(const std::vector<T>& v) {
    return v[size_t(Int(int(v.size())))];
  }

 private:
  std::mt19937_64 engine_;
};

// SplitMix64 finaliser of a combination: a seed for a sub-stream.
uint64_t Mix(uint64_t a, uint64_t b);
uint64_t Mix(uint64_t a, uint64_t b, uint64_t c);

enum class TextureKind : uint8_t {
  kFloor,     // tiled stone floor, tiles aligned in world coordinates
  kCeiling,   // suspended ceiling tile with lights and vents (repeats)
  kSkylight,  // glazed roof over a void (repeats)
  kWindow,    // shop window: shelves, products, posters, mullions
  kDoor,      // glass shop door (a few shared designs: identical everywhere)
  kExitDoor,  // emergency exit door with a green sign (shared)
  kFascia,    // painted band above the shop front
  kSign,      // shop sign: name, logo, tagline
  kBlade,     // small sign hung perpendicular to the wall
  kPillar,    // marble cladding of pillars (shared, repeats)
  kPoster,    // advert: procedural pattern, headline, small print
  kMural,     // decorated end wall with a directory board
  kRailing,   // balustrade with see-through gaps (alpha, repeats)
  kSlab,      // edge of the floor slab around a void (repeats)
  kWall,      // painted wall (plain colour in `style`), little texture
  kPerson,    // a person's silhouette (alpha), for query occlusions
  kUvDebug,   // tests: B = 255 u, G = 255 v, R = style
  // Appended (the values above key every texture): a closed roller shutter,
  // pale metal slats with shallow grooves, almost no texture (hard frames).
  kShutter,
};

struct TextureSpec {
  TextureKind kind = TextureKind::kWall;
  uint64_t seed = 0;
  int width = 64, height = 64;        // texels of level 0
  double px_per_m = 100;              // texels per metre
  bool wrap = false;                  // repeats beyond [0, 1] (else clamps)
  bool alpha = false;                 // has an alpha channel: texels under 128 are holes
  int style = 0;                      // kind-specific variant (category, design, colour)
  std::string text, text2;            // sign name, tagline, ...
  double origin_x = 0, origin_z = 0;  // kFloor: world (x, z) of texel (0, 0)'s corner
  uint64_t tile_seed = 0;             // kFloor: the floor level's tile colours
  uint64_t key = 0;                   // content hash, set by Finalize()

  // Sets `key` from every field; call after filling the spec.
  void Finalize();
};

using TextureRef = std::shared_ptr<const TextureSpec>;
TextureRef MakeTexture(TextureSpec spec);  // Finalize()s a copy

// BGR (CV_8UC3) or, for alpha specs, BGRA (CV_8UC4) texels.
cv::Mat GenerateTexture(const TextureSpec& spec);

// A generated texture with its mip pyramid (levels[0] is full size).
struct Texture {
  std::vector<cv::Mat> levels;
  bool alpha = false;
  bool wrap = false;
  size_t bytes = 0;
};

class TextureCache {
 public:
  explicit TextureCache(size_t budget_bytes = size_t(1) << 30) : budget_(budget_bytes) {}
  // Thread-safe. Generates (outside the lock) on a miss.
  std::shared_ptr<const Texture> Get(const TextureSpec& spec);
  size_t bytes() const;
  size_t generated() const;

 private:
  struct Entry {
    std::shared_ptr<const Texture> texture;
    std::list<uint64_t>::iterator lru;
  };
  mutable std::mutex mu_;
  std::unordered_map<uint64_t, Entry> map_;
  std::list<uint64_t> lru_;  // front: most recent
  size_t budget_;
  size_t bytes_ = 0;
  size_t generated_ = 0;
};

// Builds a texture's pyramid (used by the cache; exposed for tests).
std::shared_ptr<Texture> BuildTexture(const TextureSpec& spec);

// Random store names ("Golden Bean Cafe") and the vocabulary of signs.
std::string RandomStoreName(Rng& rng);
std::string CategoryTagline(int category, Rng& rng);
constexpr int kNumCategories = 10;

}  // namespace sim
}  // namespace vloc

#endif  // VLOC_SIM_TEXTURE_H_
