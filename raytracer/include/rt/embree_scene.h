#pragma once
// The Embree side of the ray caster: one device, one scene, one geometry per core::Object (so a
// hit's geomID names the object), triangle buffers shared with core's world-space meshes, and
// analytic spheres as user geometry for the `exact` mode.
#include <cstdint>
#include <string>
#include <vector>

#include <embree3/rtcore.h>
#include <glm/glm.hpp>

#include "core/scene.h"

namespace rt {

// What the renderer needs to know about one Embree geometry.
struct GeometryInfo {
    int object = -1;                 // index into Scene::objects
    bool analyticSphere = false;     // user geometry: the object's AnalyticSphere, else its mesh
    glm::dmat4 objectFromWorld{1};   // analytic spheres: inverse of worldFromObject
    glm::dmat3 normalFromObject{1};  // analytic spheres: inverse transpose of worldFromObject
    glm::dvec3 center{0};            // analytic spheres: object space
    double radius = 1;               // analytic spheres: object space
};

class EmbreeScene {
  public:
    // Builds the BVH over `scene` (which must outlive this object: its vertex and index arrays are
    // shared, not copied). analyticSpheres: spheres become exact user geometry (the `exact`
    // mode); otherwise every object traces its tessellation. threads: 0 = all hardware threads.
    // Throws core::Error (exit 3) with Embree's message when Embree fails.
    EmbreeScene(const core::Scene& scene, bool analyticSpheres, int threads = 0);
    ~EmbreeScene();
    EmbreeScene(const EmbreeScene&) = delete;
    EmbreeScene& operator=(const EmbreeScene&) = delete;

    RTCScene handle() const { return scene_; }
    // Geometry id (as in RTCHit::geomID) -> what it is; RTC_INVALID_GEOMETRY_ID is not a key.
    const GeometryInfo& geometry(unsigned geomID) const { return geometries_[geomID]; }
    size_t geometryCount() const { return geometries_.size(); }
    // Vertex arrays that had to be copied because the mesh's vector had no 16-byte slack after
    // its last vertex (Embree reads the last vertex with a 16-byte load).
    size_t copiedVertexBuffers() const { return padded_.size(); }
    // Throws core::Error (exit 3) if Embree reported an error since the last call.
    void checkErrors() const;

  private:
    RTCDevice device_ = nullptr;
    RTCScene scene_ = nullptr;
    std::vector<GeometryInfo> geometries_;
    std::vector<std::vector<glm::vec3>> padded_; // padded copies of vertex arrays (see above)
    std::string firstError_;                      // set by Embree's error callback
    friend void embreeErrorCallback(void* user, RTCError code, const char* message);
};

// Exact ray-ellipsoid intersection in double: the nearest t in [tNear, tFar] where the world-space
// ray org + t dir meets the analytic sphere of `g` (falls back to the far root when the near one is
// cut off). Returns false on a miss.
bool intersectSphere(const GeometryInfo& g, const glm::dvec3& orgWorld, const glm::dvec3& dirWorld, double tNear,
                     double tFar, double& tHit);

// Embree's device error callback: records the first message for checkErrors().
void embreeErrorCallback(void* user, RTCError code, const char* message);

} // namespace rt
