// Surface normals of an object's points, for renderings that shade the surface the way a lit
// object looks to a camera (ImageKind::kShaded).
#pragma once

#include <Eigen/Core>
#include <vector>

namespace orthonet {

// The unit normal of each point: the direction of least spread of its `neighbours` nearest points
// (the point itself included). Its sign is arbitrary (a point cloud has no inside), so a user
// should look at |n . direction|. A point whose neighbourhood spans no plane (all of them on one
// line or on one spot) gets the zero vector. Points and normals are in the same frame.
std::vector<Eigen::Vector3f> EstimateNormals(const std::vector<Eigen::Vector3f>& points,
                                             int neighbours);

}  // namespace orthonet
