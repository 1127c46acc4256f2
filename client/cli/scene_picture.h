// The picture `orthonet scene --image` draws of what RecognizeScene found, so that a person sees
// at a glance what the robot saw: each object's points coloured, its box, its axes and its label,
// over the camera's view of an organized scene (or a view from above the table otherwise).
#pragma once

#include <string>

#include "orthonet/v1/orthonet.pb.h"

namespace orthonet::cli {

// `scene` must have been asked with return_indices. False, with `error` set, when the PCD file
// cannot be read, does not match the answer, or the picture cannot be written.
bool DrawScene(const std::string& pcd_path, const v1::RecognizeSceneResponse& scene,
               const std::string& png_path, std::string* error);

}  // namespace orthonet::cli
