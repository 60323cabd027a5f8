// Surface fragment stage: one of MODE_FLAT, MODE_GOURAUD, MODE_PHONG. Writes every AOV through
// multiple render targets (attachment order: renderer.cpp, Layer).
in vec3 vPosition;
in vec3 vNormal;
in vec2 vUv;
in float vDepth;
#ifdef MODE_GOURAUD
in vec3 vFrontAmbient;
in vec3 vFrontDiffuse;
in vec3 vFrontSpecular;
in vec3 vBackAmbient;
in vec3 vBackDiffuse;
in vec3 vBackSpecular;
#endif

uniform bool uHasTexture;
uniform sampler2D uTexture;      // linear RGBA32F texels, the scene's sampler state
uniform uint uObjectId;          // object index + 1
uniform samplerBuffer uFaceNormals; // per triangle of the object, in draw order (flat)
uniform int uTriangleOffset;     // first triangle of this draw in uFaceNormals: gl_PrimitiveID restarts per draw

layout(location = 0) out vec4 oColor;
layout(location = 1) out vec4 oAmbient;
layout(location = 2) out vec4 oDiffuse;
layout(location = 3) out vec4 oSpecular;
layout(location = 4) out vec4 oEmission;
layout(location = 5) out vec4 oNormalDepth;
layout(location = 6) out vec2 oUv;
layout(location = 7) out uint oObject;

void main() {
    // The sampler decides minification or magnification from the uv derivatives, as GL does.
    vec3 tex = uHasTexture ? texture(uTexture, vUv).rgb : vec3(1.0);
    bool flip = uTwoSided && !gl_FrontFacing; // the two-sided rule: dot(Ng, V) < 0
    Components c;
    vec3 N;
#if defined(MODE_GOURAUD)
    N = normalize(vNormal);
    if (flip) N = -N;
    if (flip) {
        c.ambient = vBackAmbient * tex;
        c.diffuse = vBackDiffuse * tex;
        c.specular = vBackSpecular;
    } else {
        c.ambient = vFrontAmbient * tex;
        c.diffuse = vFrontDiffuse * tex;
        c.specular = vFrontSpecular;
    }
    c.emission = uKe;
#else
#if defined(MODE_FLAT)
    N = texelFetch(uFaceNormals, uTriangleOffset + gl_PrimitiveID).xyz;
#else
    N = normalize(vNormal);
#endif
    if (flip) N = -N;
    vec3 V = normalize(uEye - vPosition);
    c = shade(vPosition, N, V, uKa * tex, uKd * tex, uKs, uKe, uShininess);
#endif
    // The order of core::Components::total(), so that the layers add up alike on both sides.
    oColor = vec4(c.emission + c.ambient + c.diffuse + c.specular, 1.0);
    oAmbient = vec4(c.ambient, 0.0);
    oDiffuse = vec4(c.diffuse, 0.0);
    oSpecular = vec4(c.specular, 0.0);
    oEmission = vec4(c.emission, 0.0);
    oNormalDepth = vec4(N, vDepth);
    oUv = vUv;
    oObject = uObjectId;
}
