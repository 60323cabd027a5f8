// Student bug 3: the light's factor forgotten. Point lights act as if kc = 1, kl = kq = 0 (and
// spot lights lose their cone as well): with attenuation in the scene, diffuse and specular are
// too bright everywhere a light reaches (negative losses), growing with the distance to the
// light. Compare with phong.glsl.
Components userShade(vec3 P, vec3 N, vec3 V, vec2 uv, Material m) {
    Components c = Components(vec3(0.0), vec3(0.0), vec3(0.0), m.ke);
    for (int i = 0; i < lightCount(); ++i) {
        LightAt l = lightAt(i, P); // its direction L, factor (attenuation x spot) and colours
        c.diffuse += m.kd * l.diffuse * max(dot(N, l.L), 0.0); // BUG: no l.factor
        float s = dot(N, l.L) > 0.0 ? specularLobe(dot(reflect(-l.L, N), V), m.shininess) : 0.0;
        c.specular += m.ks * l.specular * s; // BUG: no l.factor
        c.ambient += m.ka * l.ambient;
    }
    return c;
}
