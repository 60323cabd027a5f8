#pragma once
// The camera both renderers share: GL's lookAt/perspective matrices and the pixel-centre rays
// that go through exactly the points GL samples.
#include <glm/glm.hpp>

namespace core {

struct Camera {
    glm::vec3 eye{0, 0, 5};    // world space
    glm::vec3 target{0, 0, 0}; // world space
    glm::vec3 up{0, 1, 0};     // world space, not parallel to target - eye
    float fovy = 45;           // vertical field of view, degrees, in (0, 180)
    float near = 0.1f;         // view-space depth of the near plane, > 0
    float far = 100;           // view-space depth of the far plane, > near

    glm::mat4 viewFromWorld() const;               // glm::lookAt(eye, target, up)
    glm::mat4 clipFromView(float aspect) const;    // glm::perspective(radians(fovy), aspect, near, far)
    glm::vec3 forward() const;                     // unit view axis, world space
};

// A primary ray: origin + t dir, dir unit length, visible for t in [tNear, tFar] (the part whose
// view-space depth lies in [near, far]).
struct Ray {
    glm::vec3 origin{0};
    glm::vec3 dir{0, 0, -1};
    float tNear = 0;
    float tFar = 0;
};

// NDC of a continuous pixel position (x to the right, y downwards, (x + 0.5, y + 0.5) is the centre
// of pixel (x, y)): (2 px / width - 1, 1 - 2 py / height).
glm::vec2 ndcFromPixel(glm::vec2 pixel, int width, int height);

// The ray through continuous pixel position `pixel` (pass (x + 0.5, y + 0.5) for a pixel centre).
// Computed in double precision and rounded once, so it lands on the point GL samples.
Ray cameraRay(const Camera& camera, int width, int height, glm::vec2 pixel);

} // namespace core
