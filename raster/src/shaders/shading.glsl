// The shading model of docs/shading-model.md: the GLSL twin of core/src/shading.cpp, with the same
// formulas in the same order so that the two renderers round alike (they are held against each
// other to ~1e-5 by tests/gl_agreement_test.cpp). Included by both stages after the #version line.

// Lights, kLightTexels RGBA32F texels each, packed by packLights() in renderer.cpp:
//   0: type (0 ambient, 1 point, 2 spot, 3 distant), cosInner, cosOuter, exponent
//   1: position (world space)   2: direction (unit, the way the light travels)
//   3: diffuse Id (ambient: Ia)  4: specular Is          5: attenuation kc, kl, kq
// A buffer texture, so any number of lights fits (up to GL_MAX_TEXTURE_BUFFER_SIZE / 6).
const int kLightTexels = 6;
uniform samplerBuffer uLights;
uniform int uLightCount;
uniform int uSpecularModel; // 0 Phong (R.V), 1 Blinn-Phong (N.H)

struct Components {
    vec3 ambient;
    vec3 diffuse;
    vec3 specular;
    vec3 emission;
};

// The spec's cone factor given c = dot(-L, D); as core::spotFactor.
float spotFactor(float c, float cosInner, float cosOuter, float exponent) {
    float spot;
    if (c < cosOuter) {
        return 0.0;
    } else if (c >= cosInner) {
        spot = 1.0; // also the hard-edged cone when inner == outer
    } else {
        spot = (c - cosOuter) / (cosInner - cosOuter); // linear in the cosine
    }
    if (exponent > 0.0) spot *= pow(c, exponent); // c >= cosOuter >= 0 here
    return spot;
}

// The direction L from P to light i (unit) and the light's attenuation x spot factor there;
// as core::lightFactor: a distant light 1, an ambient light 0 with L = 0.
float lightFactor(int i, vec3 P, out vec3 L) {
    int base0 = i * kLightTexels;
    vec4 head = texelFetch(uLights, base0);
    int type = int(head.x);
    vec3 direction = texelFetch(uLights, base0 + 2).xyz;
    if (type == 0) {
        L = vec3(0.0);
        return 0.0;
    }
    if (type == 3) {
        L = -direction;
        return 1.0;
    }
    vec3 d = texelFetch(uLights, base0 + 1).xyz - P;
    float dist = length(d);
    L = dist > 0.0 ? d / dist : vec3(0.0);
    vec3 k = texelFetch(uLights, base0 + 5).xyz;
    float att = 1.0 / (k.x + k.y * dist + k.z * dist * dist);
    return type == 1 ? att : att * spotFactor(dot(-L, direction), head.y, head.z, head.w);
}

// The highlight's falloff base^shininess where base > 0, else 0: never pow(0, 0) and never
// pow(negative, f). Phong's base is R.V, Blinn-Phong's N.H.
float specularLobe(float base, float shininess) {
    return base > 0.0 ? pow(base, shininess) : 0.0;
}

// I = ke + sum(ka Ia) + sum(att * spot * (diffuse + specular)) at P (world space) with unit
// normal N (after the two-sided flip) and V = normalize(eye - P); ka, kd already textured.
Components shade(vec3 P, vec3 N, vec3 V, vec3 ka, vec3 kd, vec3 ks, vec3 ke, float shininess) {
    Components o;
    o.ambient = vec3(0.0);
    o.diffuse = vec3(0.0);
    o.specular = vec3(0.0);
    o.emission = ke;
    for (int i = 0; i < uLightCount; ++i) {
        int base0 = i * kLightTexels;
        if (int(texelFetch(uLights, base0).x) == 0) {
            o.ambient += ka * texelFetch(uLights, base0 + 3).xyz;
            continue;
        }
        vec3 L;
        float factor = lightFactor(i, P, L);
        if (factor == 0.0) continue; // outside the cone: contributes exactly 0
        vec3 lightDiffuse = texelFetch(uLights, base0 + 3).xyz;
        vec3 lightSpecular = texelFetch(uLights, base0 + 4).xyz;
        float nDotL = dot(N, L);
        vec3 diffuse = kd * lightDiffuse * max(nDotL, 0.0);
        float base;
        if (uSpecularModel == 0) {
            vec3 r = 2.0 * nDotL * N - L;
            base = dot(r, V);
        } else {
            vec3 h = normalize(L + V);
            base = dot(N, h);
        }
        // No highlight on the unlit side.
        float s = nDotL > 0.0 ? specularLobe(base, shininess) : 0.0;
        vec3 specular = ks * lightSpecular * s;
        o.diffuse += factor * diffuse;
        o.specular += factor * specular;
    }
    return o;
}

// The material of the current draw (one draw per object and material).
uniform vec3 uKa;
uniform vec3 uKd;
uniform vec3 uKs;
uniform vec3 uKe;
uniform float uShininess;
uniform vec3 uEye;       // world space
uniform bool uTwoSided;
