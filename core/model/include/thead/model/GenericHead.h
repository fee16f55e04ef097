#pragma once
// The generic head model, built procedurally from a few anatomical measurements (an adult
// head: 63 mm between the pupils, 150 mm across, mouth 72 mm below the eye line). The model
// shipped in resources/model/generic/ is this, written by `thead model generate`; the shape
// functions are public so that deformers (the virtual talent) keep moved vertices on the face.

#include <algorithm>

#include <glm/vec2.hpp>

#include "thead/model/HeadModel.h"

namespace thead::core {

/// Measurements of the generic head (mm, head frame).
struct GenericHeadShape {
  glm::dvec3 skullCentre{0, -20, -90};  ///< centre of the ellipsoid of the head
  glm::dvec3 skullRadii{74, 112, 92};   ///< half-width, half-height, half-depth
  double eyeSeparation = 62;            ///< between the globe centres
  double globeRadius = 12;
  double eyeHalfWidth = 14;   ///< corner to centre of the opening
  double upperLidOpen = 5.5;  ///< upper lid above the eye centre, open eye
  double lowerLid = 4.5;      ///< lower lid below the eye centre
  glm::dvec2 mouthCentre{0, -72};
  double mouthHalfWidth = 25;    ///< neutral, corner to centre
  double upperLipThickness = 7;  ///< inner to outer contour at the midline
  double lowerLipThickness = 9;
  /// The chin, below the mouth centre (an adult's stomion to menton is 40-55 mm).
  double chinBelowMouth = 46;
  /// The mouth part reaches this far below the mouth centre: past the chin of a dropped jaw,
  /// into the neck, where its mask blends (thesis Fig. 2.4).
  double mouthPartDown = 72;
  glm::dvec2 nostril{10, -47};  ///< the left nostril (x mirrored for the right)
  double partOffset = 1.5;      ///< parts sit this far in front of the base face (their quads are larger)

  /// The face surface (no dents for eye openings or mouth cavity): z at (x, y), mm.
  double surfaceZ(double x, double y) const;
  /// The base face's depth: the surface with the mouth cavity and eye openings pushed in.
  double baseZ(double x, double y) const;
  /// Eye globe centre for side +1 (left, +x) or -1 (right).
  glm::dvec3 globeCentre(int side) const;
  /// z on the eye globe's front at (x, y), or the surface if outside the globe.
  double globeZ(int side, double x, double y) const;
  /// Depth of a mouth-part vertex at (x, y) on ring r (the part sits on the surface).
  /// Below the chin the part is a curtain at the chin's depth (the head's ellipsoid would fall
  /// away there, and a frontal view sees the neck close behind the chin).
  double mouthZ(double x, double y, int ring) const {
    (void)ring;
    return surfaceZ(x, std::max(y, mouthCentre.y - chinBelowMouth)) + partOffset;
  }
  /// Depth of an eye-part vertex at (x, y) on ring r: the lid rings (0, 1) lie on the globe.
  double eyeZ(int side, double x, double y, int ring) const;
};

/// Builds the generic model: base face (about 1500 quads), mouth (64 quads in 5 rings of 16),
/// eye parts (64 quads each), half-sphere globes and teeth, with every required landmark.
HeadModel buildGenericHead(const GenericHeadShape& shape = {});

/// Contour points of a ring-shaped part: a closed curve through (+hw, 0), (0, up), (-hw, 0),
/// (0, -down) relative to a centre, for segment s of n (segment 0 at +x, counter-clockwise).
glm::dvec2 ringPoint(double halfWidth, double up, double down, int segment, int segments);

}  // namespace thead::core
