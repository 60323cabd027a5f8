// Surface fragment stage: one of MODE_FLAT, MODE_GOURAUD, MODE_PHONG. Writes every AOV through
// multiple render targets (attachment order: renderer.cpp, Layer).
in vec3 vPosition;
in vec3 vNormal;
in vec2 vUv;
in float vDepth;
#ifdef MODE_FLAT
flat in vec3 vFaceNormal;
#endif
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
    // The two-sided rule (dot(Ng, V) < 0 flips N): shaded with the normal as given on a front face,
    // or on any face when one-sided. gl_FrontFacing is only ever OR-ed or selected on, never negated
    // or compared: Mesa's softpipe (22.3) hands it to integer logic as 1.0f/0.0f, so that
    // `uTwoSided && !gl_FrontFacing` is true on front faces (docs/gl-drivers.md).
    bool asGiven = gl_FrontFacing || !uTwoSided;
    Components c;
    vec3 N;
#if defined(MODE_GOURAUD)
    N = normalize(vNormal);
    N = asGiven ? N : -N;
    c.ambient = (asGiven ? vFrontAmbient : vBackAmbient) * tex;
    c.diffuse = (asGiven ? vFrontDiffuse : vBackDiffuse) * tex;
    c.specular = asGiven ? vFrontSpecular : vBackSpecular;
    c.emission = uKe;
#else
#if defined(MODE_FLAT)
    N = vFaceNormal; // not gl_PrimitiveID: softpipe (22.3) draws nothing when a fragment shader reads it
#else
    N = normalize(vNormal);
#endif
    N = asGiven ? N : -N;
    vec3 V = normalize(uEye - vPosition);
#if defined(USER_SHADER)
    c = userShade(vPosition, N, V, vUv, Material(uKa * tex, uKd * tex, uKs, uKe, uShininess));
#else
    c = shade(vPosition, N, V, uKa * tex, uKd * tex, uKs, uKe, uShininess);
#endif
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
