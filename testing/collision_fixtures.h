// Procedural object libraries with real-world sizes and masses, built in memory (no files):
// fixtures for gen's tests and benchmarks when samples/objects.yaml is not at hand.
#pragma once

#include <string>

#include "formats/assets.h"

namespace bingrasp {

// An asset from a mesh in metres: mass properties computed, `sha256` a stable stand-in
// derived from the name and the vertices (it keys the collision cache).
Asset MakeProceduralAsset(const std::string& name, const TriangleMesh& mesh, double mass_kg,
                          double friction = 0.5, CollisionShape collision = CollisionShape::kAuto);

// Convex-ish objects: box, can, bottle, sphere, thin plate, cracker box.
AssetLibrary ConvexProceduralAssets();
// Concave objects: mug with a handle, bowl, banana-like arc, torus.
AssetLibrary ConcaveProceduralAssets();
// Both sets together (10 objects).
AssetLibrary MixedProceduralAssets();
// The mug alone.
AssetLibrary MugProceduralAssets();

}  // namespace bingrasp
