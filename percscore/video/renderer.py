"""The moderngl renderer: one headless context, one framebuffer, one readback per frame.

Draw order per frame: floor (with grid), planar shadows, drums and body (instanced, one
draw per primitive kind), impact markers, mallet-tip trails, text panels.  The projection
is flipped vertically so the framebuffer's first row is the picture's top row: the
readback is the image as-is, with no extra copy to flip it.
"""

from __future__ import annotations

import numpy as np

import moderngl

from percscore.video import meshes, shaders
from percscore.video import video_constants as C
from percscore.video.camera import Camera, camera_for
from percscore.video.overlay import info_panel, info_state, legend_entries, legend_panel
from percscore.video.scene import INSTANCE_FLOATS, Scene

_FLIP = np.diag([1.0, -1.0, 1.0, 1.0])
_IDENTITY_INSTANCE = np.array([[0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 1, 1, 1, 1, 1, 1, 1]], dtype=np.float32)
_INSTANCE_FORMAT = "3f 3f 3f 3f 3f 4f/i"
_INSTANCE_ATTRS = ("i_pos", "i_c0", "i_c1", "i_c2", "i_scale", "i_color")


def create_context() -> moderngl.Context:
    """A standalone OpenGL 3.3 context: EGL first (headless, GPU or Mesa llvmpipe), then
    the platform default (GLX/WGL/CGL) where EGL is missing."""
    try:
        return moderngl.create_standalone_context(require=330, backend="egl")
    except Exception:  # noqa: BLE001 - any EGL failure means: try the default backend
        return moderngl.create_standalone_context(require=330)


class Renderer:
    """Draws a :class:`Scene` into an RGB frame of ``width`` x ``height`` pixels.

    ``frame(t)`` returns the (height, width, 3) uint8 picture at time ``t`` (s); the array
    is a buffer reused by the next call (copy it to keep it).
    """

    def __init__(self, scene: Scene, width: int, height: int, camera: str = "front",
                 ctx: moderngl.Context | None = None) -> None:
        self.scene, self.width, self.height, self.camera_name = scene, width, height, camera
        camera_for(camera, scene.places, 0.0, width, height)  # validates the preset name
        self._own_ctx = ctx is None
        self.ctx = ctx = ctx or create_context()
        self._color = ctx.renderbuffer((width, height), components=3)
        self._depth = ctx.depth_renderbuffer((width, height))
        self.fbo = ctx.framebuffer(color_attachments=[self._color], depth_attachment=self._depth)
        self.buffer = np.empty((height, width, 3), dtype=np.uint8)

        self.solid = ctx.program(vertex_shader=shaders.SOLID_VS, fragment_shader=shaders.SOLID_FS)
        self.trail_prog = ctx.program(vertex_shader=shaders.TRAIL_VS, fragment_shader=shaders.TRAIL_FS)
        self.overlay_prog = ctx.program(vertex_shader=shaders.OVERLAY_VS, fragment_shader=shaders.OVERLAY_FS)
        self._set_lighting()

        # Unit primitives, each with a dynamic instance buffer.
        self._prims = {}
        unit = {"sphere": meshes.unit_sphere(), "cylinder": meshes.unit_cylinder(), "box": meshes.unit_cube()}
        for name, mesh in unit.items():
            vbo = ctx.buffer(mesh.tobytes())
            ibo = ctx.buffer(reserve=scene.max_instances * INSTANCE_FLOATS * 4, dynamic=True)
            vao = ctx.vertex_array(self.solid, [(vbo, "3f 3f 3f", "in_pos", "in_norm", "in_col"),
                                                (ibo, _INSTANCE_FORMAT, *_INSTANCE_ATTRS)])
            self._prims[name] = (vao, ibo)
        # Static meshes drawn with one identity instance.
        ident = ctx.buffer(_IDENTITY_INSTANCE.tobytes())
        drums = meshes.static_scene(scene.places)
        if len(drums):
            self._drums = self._static_vao(drums, ident)
        else:
            self._drums = None
        self._floor = self._static_vao(meshes.floor_quad(C.FLOOR_HALF_M), ident)
        # Markers: disc + ring meshes, instanced.
        n_imp = max(1, len(scene.performance.impacts))
        self._marker_ibo = ctx.buffer(reserve=n_imp * 2 * INSTANCE_FLOATS * 4, dynamic=True)
        ring_inner = 1.0 - C.MARKER_RING_WIDTH_M / C.MARKER_RADIUS_M
        self._disc_vao = self._instanced_vao(meshes.unit_disc(), self._marker_ibo)
        self._ring_vao = self._instanced_vao(meshes.unit_ring(ring_inner), self._marker_ibo)
        # Trails: 6 vertices per segment, 3 + 3 + 1 + 4 floats each.
        n_pts = int(C.TRAIL_S * scene.performance.frame_rate_hz / C.TRAIL_STRIDE) + 3
        self._trail_vbo = ctx.buffer(reserve=max(1, len(scene.performance.hands)) * n_pts * 6 * 11 * 4, dynamic=True)
        self._trail_vao = ctx.vertex_array(self.trail_prog, [(self._trail_vbo, "3f 3f 1f 4f", "in_pos", "in_next",
                                                              "in_side", "in_color")])
        # Overlay: a unit quad; the panels' textures are made on demand.
        quad = np.array([0, 0, 1, 0, 1, 1, 0, 0, 1, 1, 0, 1], dtype=np.float32)
        self._quad_vao = ctx.vertex_array(self.overlay_prog, [(ctx.buffer(quad.tobytes()), "2f", "in_uv")])
        self._info_key = None
        self._info_tex: moderngl.Texture | None = None
        entries = legend_entries(scene.color_by, scene.performance.hands, scene.has_stray)
        if scene.color_by == "mode":
            entries = [e for e in entries if not e[0].startswith("impact: ")
                       or e[0][len("impact: "):] in scene.modes_used + ("stray",)]
        self._legend_img = legend_panel(entries, height)
        self._legend_tex = self._texture(self._legend_img)

    # --- setup helpers ---------------------------------------------------------------
    def _static_vao(self, mesh: np.ndarray, ident: moderngl.Buffer):
        vbo = self.ctx.buffer(mesh.tobytes())
        vao = self.ctx.vertex_array(self.solid, [(vbo, "3f 3f 3f", "in_pos", "in_norm", "in_col"),
                                                 (ident, _INSTANCE_FORMAT, *_INSTANCE_ATTRS)])
        return vao

    def _instanced_vao(self, mesh: np.ndarray, ibo: moderngl.Buffer):
        vbo = self.ctx.buffer(mesh.tobytes())
        return self.ctx.vertex_array(self.solid, [(vbo, "3f 3f 3f", "in_pos", "in_norm", "in_col"),
                                                  (ibo, _INSTANCE_FORMAT, *_INSTANCE_ATTRS)])

    def _set_lighting(self) -> None:
        u = self.solid
        u["u_key_dir"].value = C.KEY_DIR
        u["u_fill_dir"].value = C.FILL_DIR
        u["u_sky"].value = C.SKY_COLOR
        u["u_ground"].value = C.GROUND_COLOR
        u["u_background"].value = C.BACKGROUND
        u["u_grid_color"].value = C.FLOOR_GRID_COLOR
        u["u_floor_color"].value = C.FLOOR_COLOR
        u["u_key"].value = C.KEY_STRENGTH
        u["u_fill"].value = C.FILL_STRENGTH
        u["u_specular"].value = C.SPECULAR
        u["u_shininess"].value = C.SHININESS
        u["u_shadow_alpha"].value = C.SHADOW_ALPHA
        u["u_grid"].value = C.FLOOR_GRID_M
        u["u_floor_half"].value = C.FLOOR_HALF_M
        u["u_floor_z"].value = 0.0

    def _texture(self, img: np.ndarray) -> moderngl.Texture:
        tex = self.ctx.texture((img.shape[1], img.shape[0]), 4, np.ascontiguousarray(img).tobytes())
        tex.filter = (moderngl.NEAREST, moderngl.NEAREST)  # panels are drawn 1:1 in pixels
        return tex

    # --- per frame -------------------------------------------------------------------
    def camera(self, t: float) -> Camera:
        return camera_for(self.camera_name, self.scene.places, t, self.width, self.height)

    def frame(self, t: float) -> np.ndarray:
        """Render the picture at ``t`` (s) and read it back into ``self.buffer``."""
        ctx, scene = self.ctx, self.scene
        cam = self.camera(t)
        vp = (_FLIP @ cam.view_proj).T.astype("f4").tobytes()  # GLSL wants column-major
        self.fbo.use()
        ctx.viewport = (0, 0, self.width, self.height)
        ctx.clear(*C.BACKGROUND, 1.0, depth=1.0)
        ctx.enable(moderngl.DEPTH_TEST)
        ctx.disable(moderngl.CULL_FACE)
        ctx.blend_func = moderngl.SRC_ALPHA, moderngl.ONE_MINUS_SRC_ALPHA
        s = self.solid
        s["u_view_proj"].write(vp)
        s["u_eye"].value = tuple(float(x) for x in cam.eye)

        inst = scene.instances(t)
        counts = {}
        for name, (vao, ibo) in self._prims.items():
            a = inst[name]
            counts[name] = len(a)
            if len(a):
                ibo.write(a.tobytes())
        # Floor with grid, then the shadows on it, both without depth writes: nothing
        # is below the floor, so painter's order suffices and nothing z-fights with it.
        ctx.disable(moderngl.BLEND)
        ctx.depth_mask = False
        s["u_mode"].value = 3
        self._floor.render(moderngl.TRIANGLES)
        s["u_mode"].value = 1
        if self._drums is not None:
            self._drums.render(moderngl.TRIANGLES)
        for name, (vao, _) in self._prims.items():
            if counts[name]:
                vao.render(moderngl.TRIANGLES, instances=counts[name])
        ctx.depth_mask = True
        s["u_mode"].value = 0
        if self._drums is not None:
            self._drums.render(moderngl.TRIANGLES)
        for name, (vao, _) in self._prims.items():
            if counts[name]:
                vao.render(moderngl.TRIANGLES, instances=counts[name])

        ctx.enable(moderngl.BLEND)
        ctx.depth_mask = False
        self._draw_markers(t)
        self._draw_trails(t, vp)
        ctx.disable(moderngl.DEPTH_TEST)
        self._draw_overlay(t)
        ctx.depth_mask = True
        self.fbo.read_into(self.buffer, components=3, alignment=1)
        return self.buffer

    def _draw_markers(self, t: float) -> None:
        m = self.scene.markers(t)
        n = len(m.pos)
        if not n:
            return
        fade = 1.0 - m.age / C.MARKER_FADE_S
        grow = 1.0 + (C.MARKER_RING_GROWTH - 1.0) * (m.age / C.MARKER_FADE_S)
        a = np.zeros((2 * n, INSTANCE_FLOATS), dtype=np.float32)
        a[:, 3], a[:, 7], a[:, 11] = 1.0, 1.0, 1.0
        for k, (scale, alpha) in enumerate(((np.ones(n), 0.9 * fade), (grow, fade))):
            rows = slice(k * n, (k + 1) * n)
            a[rows, 0:3] = m.pos
            r = C.MARKER_RADIUS_M * scale
            a[rows, 12], a[rows, 13], a[rows, 14] = r, r, 1.0
            a[rows, 15:18] = m.rgb
            a[rows, 18] = alpha
        self.solid["u_mode"].value = 2
        # Discs, then rings, from the same instance buffer (rewritten between the draws).
        self._marker_ibo.write(a[:n].tobytes())
        self._disc_vao.render(moderngl.TRIANGLES, instances=n)
        self._marker_ibo.write(a[n:].tobytes())
        self._ring_vao.render(moderngl.TRIANGLES, instances=n)

    def _draw_trails(self, t: float, vp: bytes) -> None:
        p = self.scene.performance
        parts = []
        for h, hand in enumerate(p.hands):
            pts, ages = self.scene.trail(h, t)
            if len(pts) < 2:
                continue
            rgb = np.asarray(C.HAND_COLORS.get(hand, (0.3, 0.3, 0.3)))
            alpha = np.clip(1.0 - ages / C.TRAIL_S, 0.0, 1.0) * 0.95
            p0, p1 = pts[:-1], pts[1:]
            a0, a1 = alpha[:-1], alpha[1:]
            seg = len(p0)
            v = np.zeros((seg, 6, 11), dtype=np.float32)
            # corners: (start, -1), (start, +1), (end, -1), (end, +1) -> two triangles
            corner_pos = [p0, p0, p1, p1, p0, p1]
            corner_side = [-1.0, 1.0, -1.0, -1.0, 1.0, 1.0]
            corner_alpha = [a0, a0, a1, a1, a0, a1]
            d = p1 - p0
            for c in range(6):
                v[:, c, 0:3] = corner_pos[c]
                v[:, c, 3:6] = corner_pos[c] + d
                v[:, c, 6] = corner_side[c]
                v[:, c, 7:10] = rgb
                v[:, c, 10] = corner_alpha[c]
            parts.append(v.reshape(-1, 11))
        if not parts:
            return
        data = np.concatenate(parts)
        self._trail_vbo.write(data.tobytes())
        tp = self.trail_prog
        tp["u_view_proj"].write(vp)
        tp["u_viewport"].value = (self.width / 2.0, self.height / 2.0)
        tp["u_width_px"].value = C.TRAIL_WIDTH_PX * self.height / 720.0
        self._trail_vao.render(moderngl.TRIANGLES, vertices=len(data))

    def _draw_overlay(self, t: float) -> None:
        state = info_state(self.scene.performance.timeline, t)
        if state != self._info_key:
            if self._info_tex is not None:
                self._info_tex.release()
            self._info_tex = self._texture(info_panel(state, self.height))
            self._info_key = state
        m = int(round(C.PANEL_MARGIN_PX * self.height / 720))
        tex = self._info_tex
        self._blit(tex, m, m)
        lh, lw = self._legend_img.shape[:2]
        self._blit(self._legend_tex, m, self.height - m - lh)

    def _blit(self, tex: moderngl.Texture, x: int, y: int) -> None:
        """Draw a texture 1:1 with its top-left corner at pixel (x, y) from the top-left."""
        w, h = tex.size
        W, H = self.width, self.height
        # Framebuffer rows are flipped (row 0 = top), so pixel y maps to NDC 2y/H - 1.
        x0, x1 = 2 * x / W - 1, 2 * (x + w) / W - 1
        y0, y1 = 2 * y / H - 1, 2 * (y + h) / H - 1
        self.overlay_prog["u_rect"].value = (x0, y0, x1, y1)
        tex.use(0)
        self.overlay_prog["u_tex"].value = 0
        self._quad_vao.render(moderngl.TRIANGLES)

    def release(self) -> None:
        if self._own_ctx:
            self.ctx.release()

    def __enter__(self) -> "Renderer":
        return self

    def __exit__(self, *exc) -> None:
        self.release()
