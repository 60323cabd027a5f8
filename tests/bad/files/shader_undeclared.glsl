Components userShade(vec3 P, vec3 N, vec3 V, vec2 uv, Material m) {
    Components c;
    c.ambient = m.ka * undefinedThing;
    return c;
}

