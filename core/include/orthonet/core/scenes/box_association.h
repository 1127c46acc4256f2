// Which objects of a new frame are the objects already followed: an optimal one-to-one
// assignment (the Hungarian method, dlib's max_cost_assignment) of the frame's boxes to the
// followed ones by the distance between their centres in a fixed (world) frame. A greedy nearest
// pair first can take the one box another object needed; the assignment minimises the summed
// distance over all pairs. A pair whose centres are farther apart than `gate` x the larger of the
// two boxes' diagonals is never made: the object moved too far, or it is another object.
#pragma once

#include <Eigen/Core>

#include <cstddef>
#include <optional>
#include <span>
#include <vector>

namespace orthonet {

struct WorldBox {
  Eigen::Vector3f centre = Eigen::Vector3f::Zero();  // in the fixed frame
  float diagonal = 0;                                // of the object's tight box
};

// For each box of `frame`, the index of the followed box it continues, or nullopt (a new
// object). Each followed box continues at most one.
std::vector<std::optional<std::size_t>> AssociateBoxes(std::span<const WorldBox> followed,
                                                       std::span<const WorldBox> frame,
                                                       float gate = 0.5f);

}  // namespace orthonet
