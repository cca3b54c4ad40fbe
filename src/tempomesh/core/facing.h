// Which way a captured performer faces: the horizontal direction of the front (where the toes
// point), found from the geometry, so that a player opens on the performer's face and not on
// the back (a package records it: docs/STREAMING.md, "front").
#pragma once

#include "tempomesh/core/mesh.h"

namespace tempomesh {

/// Options of `estimate_front`. The subject stands upright on `up` (+Y, as captures and glTF
/// have it); heights are shares of its extent along `up`.
struct FrontOptions {
  Vec3 up = Vec3::UnitY();
  /// The band whose horizontal spread gives the front-back axis (the shoulders: a body is
  /// wider than deep there, and swinging arms move least), from and to this share of the height.
  double torso_from = 0.75, torso_to = 0.85;
  /// The feet (soles to the toes' top) and the shins above them: each foot reaches forward of
  /// its shin, which gives the axis its sign.
  double feet_to = 0.05, shins_from = 0.08, shins_to = 0.25;
};

/// Where the subject faces.
struct FrontEstimate {
  Vec3 front = Vec3::UnitZ();  ///< Unit, at right angles to `up`; +Z where nothing is found.
  /// How far the feet reach forward of the shins, as a share of the height (a standing
  /// person: 0.01-0.04); 0 when the cues are missing (too few faces in a band, a body as
  /// deep as wide). Below 0.003 the sign is a guess: a caller may prefer a default.
  double confidence = 0.0;
  bool found = false;  ///< Both cues were there (else `front` is +Z).
};

/// Estimates the front of an upright figure from its surface (area-weighted, so a fine and a
/// coarse triangulation of one surface agree): the front-back axis is the least horizontal
/// spread of the shoulder band, its sign the side the feet reach to from their shins.
FrontEstimate estimate_front(const Mesh& mesh, const FrontOptions& options = {});

}  // namespace tempomesh
