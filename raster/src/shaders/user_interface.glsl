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
// shading.glsl is the cone factor for c = dot(-L, direction), specularLobe(base, shininess) the
// highlight's base^shininess (0 where base <= 0).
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

// Light i as it arrives at P, from the same code as our own lighting (lightFactor of
// shading.glsl): what is left to a user's shader is the reflection model.
struct LightAt {
    vec3 L;         // the unit direction from P to the light (0 for an ambient light)
    float factor;   // attenuation x spot factor at P: 1 for a distant light, 0 for an ambient one
    vec3 ambient;   // an ambient light's Ia; 0 for the others
    vec3 diffuse;   // Id; 0 for an ambient light
    vec3 specular;  // Is; 0 for an ambient light
};
LightAt lightAt(int i, vec3 P) {
    Light l = sceneLight(i);
    bool ambient = l.type == kAmbientLight;
    LightAt a;
    a.factor = lightFactor(i, P, a.L);
    a.ambient = ambient ? l.diffuse : vec3(0.0);
    a.diffuse = ambient ? vec3(0.0) : l.diffuse;
    a.specular = ambient ? vec3(0.0) : l.specular;
    return a;
}

Components userShade(vec3 P, vec3 N, vec3 V, vec2 uv, Material m);
