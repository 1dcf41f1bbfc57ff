// The user's body, one concept for every command (issue 17): what the user says about the wearer
// (BodySpec, or a body file), the body the tracker and the physics use (UserBody: skeleton, bone
// lengths b, segment masses and inertias), the one rule that chooses it, the body file's JSON, and
// the mesh a viewer shows.
#pragma once

#include <array>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "body/body_model.h"
#include "body/body_tables.h"
#include "body/imu_sites.h"
#include "body/mpfb2.h"

namespace psp::body {

/// The wearer: paper mode (the template scaled to the stature, paper Eq. 1) when age < 0, else
/// realistic (MPFB2 shape space at that age, sex and stature).
struct BodySpec {
  double height_m = 1.768;
  double age = -1;
  char sex = 'm';
  bool validate(std::string* error) const;  // names the field: "height_m ...", "age ..."
};

struct UserBody {
  BodyShape shape;
  std::array<SegmentInertia, kNumJoints> segments;
  std::array<float, kNumBones> b{};  // bone lengths, the retargeters' input (paper Eq. 1)
  std::string describe;
};
UserBody make_body(const BodySpec& spec);

/// Segment inertias for a body without a mesh: the template's, each scaled by the body's segment
/// mass and bone length (COM x length ratio, inertia x mass ratio x length ratio^2).
std::array<SegmentInertia, kNumJoints> segments_from_masses(
    const BodyShape& shape, const std::array<double, kNumJoints>& segment_mass);

/// What the user said about the wearer (the CLI's --body, --height, --age, --sex).
struct BodyChoice {
  std::string body_file;  // a body file (wins over everything)
  double height_m = 0;    // 0: not given
  double age = -1;        // realistic body when >= 0 (with height_m)
  char sex = 'm';
};
struct ChosenBody {
  BodySpec spec;  // what outputs record about the wearer (a body file: its height, age unknown)
  UserBody body;
};
/// The one rule of every command: a body file, else the height given (with age and sex), else the
/// wearer the input names (`recorded`: a recording's or a result's), else the template when
/// `template_if_unknown`, else psp::Error asking for --height.
ChosenBody choose_body(const BodyChoice& choice, const std::optional<BodySpec>& recorded,
                       bool template_if_unknown = false);
/// The same rule for the spec alone (choice.body_file must be empty: a body file is no spec).
BodySpec choose_spec(const BodyChoice& choice, const std::optional<BodySpec>& recorded,
                     bool template_if_unknown = false);

/// The body file `psp body --json` writes (offsets, feet, head top, height, segments, and the IMU
/// sites when the body has a mesh) and `--body` reads. `source` and `params` describe how it was
/// made (informative, not read back).
nlohmann::json body_file_json(const BodyShape& shape,
                              const std::array<SegmentInertia, kNumJoints>& segments,
                              const std::string& source, const nlohmann::json& params,
                              const std::array<ImuSite, kImus>* sites = nullptr);
/// Reads a body file; throws psp::Error naming the file and the field.
UserBody load_body_file(const std::string& path);
/// The same from its JSON (`where` names it in errors).
UserBody body_from_json(const nlohmann::json& j, const std::string& where);

/// The skinned mesh of a spec for display: the MPFB2 body at that age, sex and height, or in paper
/// mode the template's mesh scaled like its bones.
BodyModel mesh_body(const Mpfb2Assets& assets, const BodySpec& spec);

}  // namespace psp::body
