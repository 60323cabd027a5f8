// Surface vertex stage for every mode. MODE_GOURAUD evaluates the model here, once with the
// vertex normal (front) and once with it negated (back), for the fragment to pick by facing.
// MODE_FLAT draws unindexed triangles (three vertices each) that carry their face normal.
layout(location = 0) in vec3 aPosition; // world space
layout(location = 1) in vec3 aNormal;   // world space, unit
layout(location = 2) in vec2 aUv;
#ifdef MODE_FLAT
layout(location = 3) in vec3 aFaceNormal; // the triangle's unit normal, the same at its three vertices
#endif

uniform mat4 uClipFromWorld;
uniform mat4 uViewFromWorld;

out vec3 vPosition; // world space
out vec3 vNormal;   // world space, interpolated (not unit)
out vec2 vUv;
out float vDepth;   // view-space distance along the view axis
#ifdef MODE_FLAT
flat out vec3 vFaceNormal;
#endif
#ifdef MODE_GOURAUD
// Ambient and diffuse without the texture (the fragment multiplies by T(uv)), specular apart:
// the separate-specular rule.
out vec3 vFrontAmbient;
out vec3 vFrontDiffuse;
out vec3 vFrontSpecular;
out vec3 vBackAmbient;
out vec3 vBackDiffuse;
out vec3 vBackSpecular;
#ifdef USER_SHADER
out vec3 vFrontEmission; // the user's emission (ours is the material's, uKe, in the fragment)
out vec3 vBackEmission;
#endif
#endif

// The vertex's lighting with normal N: ours, or the user's function (`raster --shader`) with the
// material untextured (the fragment multiplies ambient and diffuse by the texture, as ours).
Components lightVertex(vec3 N, vec3 V) {
#ifdef USER_SHADER
    return userShade(aPosition, N, V, aUv, Material(uKa, uKd, uKs, uKe, uShininess));
#else
    return shade(aPosition, N, V, uKa, uKd, uKs, uKe, uShininess);
#endif
}

void main() {
    vec4 world = vec4(aPosition, 1.0);
    gl_Position = uClipFromWorld * world;
    vPosition = aPosition;
    vNormal = aNormal;
    vUv = aUv;
    vDepth = -(uViewFromWorld * world).z;
#ifdef MODE_FLAT
    vFaceNormal = aFaceNormal;
#endif
#ifdef MODE_GOURAUD
    vec3 V = normalize(uEye - aPosition);
    Components front = lightVertex(aNormal, V);
    vFrontAmbient = front.ambient;
    vFrontDiffuse = front.diffuse;
    vFrontSpecular = front.specular;
    if (uTwoSided) {
        Components back = lightVertex(-aNormal, V);
        vBackAmbient = back.ambient;
        vBackDiffuse = back.diffuse;
        vBackSpecular = back.specular;
#ifdef USER_SHADER
        vBackEmission = back.emission;
#endif
    } else {
        vBackAmbient = front.ambient;
        vBackDiffuse = front.diffuse;
        vBackSpecular = front.specular;
#ifdef USER_SHADER
        vBackEmission = front.emission;
#endif
    }
#ifdef USER_SHADER
    vFrontEmission = front.emission;
#endif
#endif
}
