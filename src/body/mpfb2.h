// The MPFB2 (MakeHuman) parametric body, from babies to old age (CC0 data in
// ../shared/data/body/mpfb2): base mesh, macro targets, the game-engine rig and its skin weights.
//
// Frames: the base mesh is in decimetres with x = left, y = up, z = forward (the PSP frame, only
// the unit differs); everything this header returns is in metres in the PSP frame.
#pragma once

#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "body/skeleton.h"

namespace psp::body {

/// A sparse morph target: vertex index and offset (decimetres, mesh frame).
struct Target {
  std::vector<int> index;
  std::vector<Vec3> delta_dm;
};

/// How a rig bone end is placed on the mesh (rig.game_engine.json "strategy").
struct BonePlacement {
  enum Kind { kCube, kVertex, kMean } kind = kCube;
  std::vector<int> vertices;  // CUBE: the joint-* helper group; VERTEX: one; MEAN: the list
};

struct RigBone {
  std::string name, parent;
  BonePlacement head, tail;
};

/// The constant MPFB2 assets, loaded once from the data folder (model part of model/state).
struct Mpfb2Assets {
  std::string dir;                                 // .../body/mpfb2
  std::vector<Vec3> base_dm;                       // (19158) base mesh vertices, decimetres
  int n_body_vertices = 13380;                     // the first ones are the body, the rest helpers
  std::vector<std::array<int, 4>> body_faces;      // quads of the body group (tris repeat index 2)
  std::map<std::string, std::vector<int>> groups;  // vertex groups (joint-* cubes, ...)
  std::vector<RigBone> bones;                      // game-engine rig, 53 bones
  std::map<std::string, std::vector<std::pair<int, double>>> weights;  // bone -> (vertex, w)

  /// Loads from `mpfb2_dir`; throws psp::Error naming the file on missing or bad data.
  static std::shared_ptr<const Mpfb2Assets> load(const std::string& mpfb2_dir);
  /// A target relative to targets/macrodetails (cached; empty files give an empty target).
  const Target& target(const std::string& relative_path) const;

 private:
  mutable std::mutex mutex_;
  mutable std::map<std::string, std::unique_ptr<Target>> cache_;
};

/// MakeHuman macro sliders. Defaults are MakeHuman's neutral values.
struct MacroSliders {
  double gender = 0.5;  // 0 female, 1 male
  double age = 0.5;     // 0 = 1 y, 0.1875 = 10 y, 0.5 = 25 y, 1 = 90 y
  double muscle = 0.5;
  double weight = 0.5;
  double height = 0.5;
  double proportions = 0.5;
  double race[3] = {1.0 / 3, 1.0 / 3, 1.0 / 3};  // african, asian, caucasian
};

/// MakeHuman's age slider for an age in years (inverse of the data README's mapping).
double age_slider_from_years(double years);
double years_from_age_slider(double a);

/// The weighted macro targets for slider values: (path under targets/macrodetails, weight).
std::vector<std::pair<std::string, double>> macro_targets(const MacroSliders& s);

/// Base mesh plus the weighted targets (decimetres, mesh frame), all 19158 vertices.
std::vector<Vec3> morph_vertices(const Mpfb2Assets& a, const MacroSliders& s);

}  // namespace psp::body
