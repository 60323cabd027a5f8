// A correct Phong (docs/shading-model.md, "The model", with R = reflect(-L, N) = 2 (N.L) N - L):
// agrees with shadediff's own lighting on a scene with "specular_model": "phong" (the default).
//   shadediff diff scenes/default.json --out out --shader mine=examples/shaders/phong.glsl
﻿Components userShade(vec3 P, vec3 N, vec3 V, vec2 uv, Material m) {
    Components c = Components(vec3(0.0), vec3(0.0), vec3(0.0), m.ke);
    for (int i = 0; i < lightCount(); ++i) {
        LightAt l = lightAt(i, P); // its direction L, factor (attenuation x spot) and colours
        c.diffuse += l.factor * (m.kd * l.diffuse * max(dot(N, l.L), 0.0));
        float s = dot(N, l.L) > 0.0 ? specularLobe(dot(reflect(-l.L, N), V), m.shininess) : 0.0;
        c.specular += l.factor * (m.ks * l.specular * s);
        c.ambient += m.ka * l.ambient;
    }
    return c;
}
