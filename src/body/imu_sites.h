// The six IMU sites, valid for every body: base-mesh vertices (one topology for all MPFB2
// shapes), each sensor riding on its bone (digest section 0: IMU order and joints).
#pragma once

#include <array>

#include "body/body_model.h"
#include "core/imu_frame.h"

namespace psp::body {

// the sensor order and names: core/imu_frame.h
/// The joint whose global rotation is each sensor's orientation: elbows, knees, head, pelvis.
extern const std::array<int, kImus> kImuJoints;

/// Each sensor's bone orientation R_MB in the N-pose (arms down along the body, digest 6.3): the
/// forearms turned 90 deg about z, left [[0,1,0],[-1,0,0],[0,0,1]], right its mirror; the others
/// at rest (identity).
Mat3 npose_bone(int sensor);

/// One sensor on one body.
struct ImuSite {
  int vertex = -1;  // base-mesh vertex index
  int joint = -1;   // the bone it rides on (kImuJoints)
  Vec3 offset_j =
      Vec3::Zero();  // site position relative to the joint, joint frame (= world at rest), m
};

/// Picks the site vertices on a body by rule (done once on the template; the indices then serve
/// every shape): forearms on the back of the forearm 80-90 % of the way to the wrist, shanks on
/// the front of the shin 15-25 % below the knee, the forehead on the midline, the sacrum.
std::array<int, kImus> choose_imu_vertices(const BodyModel& body);

/// The sites of a body for given vertex indices.
std::array<ImuSite, kImus> imu_sites(const BodyModel& body, const std::array<int, kImus>& vertices);

}  // namespace psp::body
