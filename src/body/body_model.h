// A body of any age, sex and height from MPFB2: the 24-joint rest skeleton (T-pose), the skinned
// rest mesh, and the parameters that made it. Metres, PSP frame, soles on y = 0, pelvis above
// the origin.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "body/mpfb2.h"
#include "body/skeleton.h"

namespace psp::body {

/// What a user says about a body.
struct BodyParams {
  double age_years = 25.0;  // 1..90 (MakeHuman's range)
  char sex = 'm';           // 'f' or 'm'
  double height_cm = 0.0;   // 0: MPFB2's own stature for that age and sex; else met exactly
  double weight_kg = 0.0;   // 0: the weight slider below; else the slider is solved for this mass
  double muscle = 0.5;      // MakeHuman sliders, 0..1, 0.5 = average
  double weight = 0.5;
  double proportions = 0.5;
  /// Checks ranges; the message names the field, its value and the allowed range.
  bool validate(std::string* error) const;
};

/// Linear-blend-skinning weights folded onto the 24 joints: up to 4 influences per vertex.
struct SkinWeights {
  std::vector<std::array<int, 4>> joint;      // (n_vertices x 4) joint indices
  std::vector<std::array<double, 4>> weight;  // (n_vertices x 4), rows sum to 1
};

/// The body surface in the rest T-pose.
struct BodyMesh {
  std::vector<Vec3> rest;                 // (n x 3) metres, PSP frame, T-pose
  std::vector<std::array<int, 4>> faces;  // quads (a triangle repeats its third index)
  SkinWeights skin;
};

/// A generated body: skeleton + mesh + how it was made.
struct BodyModel {
  BodyShape shape;
  BodyMesh mesh;
  BodyParams params;
  MacroSliders sliders;       // the MakeHuman sliders used (height solved)
  double residual_scale = 1;  // uniform scale applied after the height slider hit its limit
};

/// Builds a body from MPFB2: macro targets by age/sex/sliders, joints placed from the rig,
/// weights folded onto the 24 joints, a T-pose by skinning (arms horizontal along +-x, legs
/// vertical), the height met by solving the height slider and scaling the residual.
/// Throws psp::Error on invalid parameters.
BodyModel build_body(const Mpfb2Assets& assets, const BodyParams& params);

/// Stature of a rest mesh: top of the head minus the sole (metres).
double measure_stature(const std::vector<Vec3>& rest_vertices);
/// Head height: top of the head down to the chin (the lowest midline face vertex moved by the
/// head joint alone), metres.
double measure_head_height(const BodyModel& body);
/// Enclosed volume of a closed mesh (divergence theorem), m^3.
double mesh_volume(const std::vector<Vec3>& vertices, const std::vector<std::array<int, 4>>& faces);
/// The whole-body density used for masses (kg/m^3; issue 3).
constexpr double kBodyDensity = 985.0;

/// The MPFB2 bone whose head is each PSP joint (game-engine rig), and back.
const char* mpfb2_bone_of_joint(int j);
/// The PSP joint a game-engine bone's skin weights go to (fingers -> hands), or -1.
int joint_of_mpfb2_bone(const std::string& bone);

}  // namespace psp::body
