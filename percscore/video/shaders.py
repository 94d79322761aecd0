"""GLSL 3.30 sources.

SOLID draws every shaded mesh: unit primitives instanced per geom (position, rotation
columns, scale, colour per instance) and the static drums (one identity instance).  Its
``u_mode`` selects lit shading (0), a planar shadow squashed onto the floor along the key
light (1, drawn as opaque darkened floor), flat unlit colour for markers (2), or the floor
with its grid (3).

TRAIL expands a polyline into a ribbon of constant pixel width in clip space, so thin
trails stay visible at any distance.

OVERLAY draws a text texture at a pixel rectangle.
"""

SOLID_VS = """
#version 330
uniform mat4 u_view_proj;
uniform int u_mode;
uniform vec3 u_key_dir;
uniform float u_floor_z;
in vec3 in_pos;
in vec3 in_norm;
in vec3 in_col;
in vec3 i_pos;
in vec3 i_c0;
in vec3 i_c1;
in vec3 i_c2;
in vec3 i_scale;
in vec4 i_color;
out vec3 v_world;
out vec3 v_norm;
out vec4 v_color;
void main() {
    mat3 R = mat3(i_c0, i_c1, i_c2);
    vec3 w = i_pos + R * (in_pos * i_scale);
    // Normals of a non-uniformly scaled solid: inverse-transpose of R*S is R*S^-1.
    v_norm = R * (in_norm / i_scale);
    if (u_mode == 1) {
        vec3 L = normalize(u_key_dir);
        w = w - L * ((w.z - u_floor_z) / L.z);
        w.z = u_floor_z + 0.001;
    }
    v_world = w;
    v_color = vec4(in_col, 1.0) * i_color;
    gl_Position = u_view_proj * vec4(w, 1.0);
}
"""

SOLID_FS = """
#version 330
uniform int u_mode;
uniform vec3 u_eye;
uniform vec3 u_key_dir;
uniform vec3 u_fill_dir;
uniform vec3 u_sky;
uniform vec3 u_ground;
uniform vec3 u_background;
uniform vec3 u_floor_color;
uniform vec3 u_grid_color;
uniform float u_key;
uniform float u_fill;
uniform float u_specular;
uniform float u_shininess;
uniform float u_shadow_alpha;
uniform float u_grid;
uniform float u_floor_half;
in vec3 v_world;
in vec3 v_norm;
in vec4 v_color;
out vec4 f_color;

vec3 lit(vec3 base, vec3 N, vec3 V) {
    vec3 K = normalize(u_key_dir);
    vec3 F = normalize(u_fill_dir);
    vec3 hemi = mix(u_ground, u_sky, 0.5 + 0.5 * N.z);
    float kd = max(dot(N, K), 0.0);
    float fd = max(dot(N, F), 0.0);
    float sp = pow(max(dot(N, normalize(K + V)), 0.0), u_shininess) * u_specular * step(0.0, kd);
    return base * (hemi + u_key * kd + u_fill * fd) + vec3(sp);
}

void main() {
    if (u_mode == 2) { f_color = v_color; return; }
    vec3 V = normalize(u_eye - v_world);
    if (u_mode == 1 || u_mode == 3) {
        // Floor (3) and shadows on it (1) share one colour function: a shadow is the floor
        // darkened, drawn opaque, so overlapping shadows never darken twice.
        vec2 g = abs(fract(v_world.xy / u_grid + 0.5) - 0.5) * u_grid;
        float line = 1.0 - smoothstep(0.004, 0.008, min(g.x, g.y));
        vec3 c = lit(mix(u_floor_color, u_grid_color, line), vec3(0.0, 0.0, 1.0), V);
        if (u_mode == 1) c *= 1.0 - u_shadow_alpha;
        // The floor fades into the background toward its edges: no visible horizon line.
        float r = length(v_world.xy) / u_floor_half;
        f_color = vec4(mix(c, u_background, smoothstep(0.35, 1.0, r)), 1.0);
        return;
    }
    vec3 N = normalize(v_norm);
    if (dot(N, V) < 0.0) N = -N;  // two-sided: open meshes (heads, hoops) seen from below
    f_color = vec4(lit(v_color.rgb, N, V), v_color.a);
}
"""

TRAIL_VS = """
#version 330
uniform mat4 u_view_proj;
uniform vec2 u_viewport;
uniform float u_width_px;
in vec3 in_pos;
in vec3 in_next;
in float in_side;
in vec4 in_color;
out vec4 v_color;
void main() {
    vec4 a = u_view_proj * vec4(in_pos, 1.0);
    vec4 b = u_view_proj * vec4(in_next, 1.0);
    vec2 sa = a.xy / a.w * u_viewport;
    vec2 sb = b.xy / b.w * u_viewport;
    vec2 d = sb - sa;
    float len = length(d);
    d = len > 1e-6 ? d / len : vec2(1.0, 0.0);
    vec2 n = vec2(-d.y, d.x) * in_side * u_width_px;  // pixels (viewport is half-size)
    a.xy += n / u_viewport * a.w * 0.5;
    v_color = in_color;
    gl_Position = a;
}
"""

TRAIL_FS = """
#version 330
in vec4 v_color;
out vec4 f_color;
void main() { f_color = v_color; }
"""

OVERLAY_VS = """
#version 330
uniform vec4 u_rect;   // x0, y0, x1, y1 in NDC
in vec2 in_uv;
out vec2 v_uv;
void main() {
    v_uv = in_uv;
    gl_Position = vec4(mix(u_rect.xy, u_rect.zw, in_uv), 0.0, 1.0);
}
"""

OVERLAY_FS = """
#version 330
uniform sampler2D u_tex;
in vec2 v_uv;
out vec4 f_color;
void main() { f_color = texture(u_tex, v_uv); }
"""
