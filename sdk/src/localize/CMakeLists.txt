vloc_add_module(vloc_localize
  SOURCES localizer.cc keypoint_cache.cc query_features.cc retrieval.cc verification.cc
          correspondences.cc pose_estimation.cc refinement.cc confidence_features.cc
          warm_up.cc guided.cc tracker.cc multi_localizer.cc place_verification.cc
          rematch.cc database_views.cc
  PUBLIC vloc_map vloc_confidence vloc_features vloc_index vloc_geometry
         opencv_core opencv_imgproc opencv_features2d opencv_calib3d)
