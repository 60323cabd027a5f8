// The interface of a user's shader (`raster --shader FILE.glsl`, docs/external.md): compiled into
// the fragment stage after shading.glsl and before the user's file. The user's file defines
//   Components userShade(vec3 P, vec3 N, vec3 V, vec2 uv, Material m);
// P world-space position, N unit normal (interpolated and normalized, after the two-sided flip),
// V = normalize(eye - P), uv the texture coordinates, m the material with ka, kd already
// multiplied by the texture. It returns the four components (ambient, diffuse, specular,
// emission) that our layers hold; their sum is the colour.
struct Material {
    vec3 ka;
    vec3 kd;
    vec3 ks;
    vec3 ke;
    float shininess;
};

// Light types, as shading.glsl packs them.
const int kAmbientLight = 0;
const int kPointLight = 1;
const int kSpotLight = 2;
const int kDistantLight = 3;

struct Light {
    int type;          // kAmbientLight, kPointLight, kSpotLight or kDistantLight
    vec3 position;     // point, spot: world space
    vec3 direction;    // spot, distant: unit, the way the light travels
    vec3 diffuse;      // Id (ambient lights: Ia)
    vec3 specular;     // Is
    vec3 attenuation;  // kc, kl, kq: att = 1 / (kc + kl d + kq d^2)
    float cosInner;    // spot: cos(inner angle)
    float cosOuter;    // spot: cos(outer angle)
    float exponent;    // spot: e
};

// Light i of lightCount() (the scene's order); spotFactor(c, cosInner, cosOuter, exponent) of
// shading.glsl is the cone factor for c = dot(-L, direction).
int lightCount() { return uLightCount; }
Light sceneLight(int i) {
    int b = i * kLightTexels;
    vec4 head = texelFetch(uLights, b);
    Light l;
    l.type = int(head.x);
    l.cosInner = head.y;
    l.cosOuter = head.z;
    l.exponent = head.w;
    l.position = texelFetch(uLights, b + 1).xyz;
    l.direction = texelFetch(uLights, b + 2).xyz;
    l.diffuse = texelFetch(uLights, b + 3).xyz;
    l.specular = texelFetch(uLights, b + 4).xyz;
    l.attenuation = texelFetch(uLights, b + 5).xyz;
    return l;
}

Components userShade(vec3 P, vec3 N, vec3 V, vec2 uv, Material m);
