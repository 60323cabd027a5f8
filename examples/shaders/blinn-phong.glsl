// A correct Blinn-Phong (docs/shading-model.md, "The model", with H = normalize(L + V)): agrees
// with shadediff's own lighting on a scene with "specular_model": "blinn-phong".
//   shadediff diff scenes/spot.json --out out --shader mine=examples/shaders/blinn-phong.glsl
Components userShade(vec3 P, vec3 N, vec3 V, vec2 uv, Material m) {
    Components c = Components(vec3(0.0), vec3(0.0), vec3(0.0), m.ke);
    for (int i = 0; i < lightCount(); ++i) {
        LightAt l = lightAt(i, P); // its direction L, factor (attenuation x spot) and colours
        c.diffuse += l.factor * (m.kd * l.diffuse * max(dot(N, l.L), 0.0));
        float s = dot(N, l.L) > 0.0 ? specularLobe(dot(N, normalize(l.L + V)), m.shininess) : 0.0;
        c.specular += l.factor * (m.ks * l.specular * s);
        c.ambient += m.ka * l.ambient;
    }
    return c;
}
