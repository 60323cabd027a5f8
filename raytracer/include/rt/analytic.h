#pragma once
// Exact ray intersection of the curved built-in shapes in their object space, in double precision:
// the torus (a quartic on the ray's chord of its bounding sphere and slab, its first real root
// isolated from the left between the inflection points and extrema of the polynomial and found by
// safeguarded Newton) and the cylinder with or without its caps. The object-space ray
// is the world ray through objectFromWorld, so its t is the world ray's t.
#include <cstdint>

#include <glm/glm.hpp>

namespace rt {

// The torus around +Y, ((x^2 + y^2 + z^2) + R^2 - r^2)^2 = 4 R^2 (x^2 + z^2), 0 < r < R: the
// smallest t in [tNear, tFar] where o + t d meets it (d need not be unit). A ray that only touches
// the surface (a double root, the silhouette) may count as a miss; a ray that passes it never hits.
bool intersectTorus(double majorRadius, double minorRadius, const glm::dvec3& o, const glm::dvec3& d, double tNear,
                    double tFar, double& tHit);
// Up to 16 object-space rays for intersectTorus16, one array per component; lanes with active[k] == 0
// are left out.
struct TorusRays16 {
    double ox[16], oy[16], oz[16], dx[16], dy[16], dz[16], tNear[16], tFar[16];
    int32_t active[16];
};
// intersectTorus over the active lanes at once, in double vectors of the CPU's width
// (rt::packetWidth): hit[k] = -1 and tHit[k] exactly where, and as, intersectTorus gives for lane k.
void intersectTorus16(double majorRadius, double minorRadius, const TorusRays16& rays, int32_t* hit, double* tHit);
// Outward unit normal of the torus at (or nearest to) object-space point p.
glm::dvec3 torusNormal(double majorRadius, const glm::dvec3& p);

// The parts of a cylinder.
enum class CylinderPart { Side, Top, Bottom };
// The cylinder x^2 + z^2 = radius^2, |y| <= halfHeight, with the discs y = +-halfHeight when caps:
// the smallest t in [tNear, tFar], and which part it lies on.
bool intersectCylinder(double radius, double halfHeight, bool caps, const glm::dvec3& o, const glm::dvec3& d,
                       double tNear, double tFar, double& tHit, CylinderPart& part);
// Outward unit normal of that part at object-space point p.
glm::dvec3 cylinderNormal(CylinderPart part, const glm::dvec3& p);

} // namespace rt
