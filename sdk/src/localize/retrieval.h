// Stage 2: image retrieval. Each query descriptor's k nearest database
// descriptors (kd-forest, or exhaustive without an index) vote for the images
// they belong to; the images with the most votes are the candidates (top-K).
#ifndef VLOC_LOCALIZE_RETRIEVAL_H_
#define VLOC_LOCALIZE_RETRIEVAL_H_

#include <cstdint>
#include <unordered_map>
#include <utility>
#include <vector>

#include "index/kd_forest.h"
#include "map/map_reader.h"

namespace vloc {

constexpr uint32_t kRetrievalNeighbours = 8;  // k of the k-NN search per query descriptor

// A tentative match of a query keypoint to a keypoint of one database image.
struct Match {
  uint32_t query;     // query keypoint
  uint32_t db_local;  // keypoint within the database image
};

struct RetrievalVotes {
  // Per database image, the query descriptors that voted for it (their match).
  std::unordered_map<uint32_t, std::vector<Match>> tentative;
  // (votes, image), most votes first, ties by image index; at most K.
  std::vector<std::pair<uint32_t, uint32_t>> ranked;
  uint32_t total_votes = 0;  // over all images not excluded
};

// Nearest neighbours of `num` descriptors (`codes`, num x descriptor_dim).
// kMapChecksum when a block of the map that the search reads fails its check.
Status SearchNeighbours(const MapView& map, KdSearcher* searcher, const int8_t* codes, size_t num,
                      uint32_t kd_max_checks, std::vector<std::vector<Neighbour>>* neighbours);

// A query descriptor votes for an image when its best neighbour there passes
// Lowe's ratio test against the second best there (or, when the search found
// only one there, against the farthest neighbour found at all). `excluded`
// (may be shorter than the image count) removes images from the ranking.
void VoteForImages(const MapView& map, const std::vector<std::vector<Neighbour>>& neighbours,
                   const std::vector<char>& excluded, uint32_t num_candidates,
                   RetrievalVotes* out);

}  // namespace vloc

#endif  // VLOC_LOCALIZE_RETRIEVAL_H_
