"""Offscreen RGB-D and segmentation rendering of one fixed camera.

One ``mjr_render`` pass fills both the colour and the depth buffer, so an RGB-D
frame costs one render, not two (``mujoco.Renderer`` renders once per mode).
The GL context is created on first use, inside the process that renders:
create environments before forking if you like, but render only after.
"""

from __future__ import annotations

# MUJOCO_GL and LP_NUM_THREADS are set before this import of mujoco: d2a_bench/__init__.py,
# which Python runs before any d2a_bench module, imports d2a_bench.gl_defaults first.
import atexit
import os
import weakref

import mujoco
import numpy as np
from numpy.typing import NDArray

from d2a_bench.camera import NO_RETURN_DEPTH_M
from d2a_bench.sim.objects import VISIBLE_GROUP


def _gl_context_class() -> type:
    """The GL context class for ``MUJOCO_GL`` (EGL unless the user chose another).

    ``mujoco.gl_context`` fixes its backend when mujoco is first imported; a
    program that imported mujoco before d2a_bench (with ``MUJOCO_GL`` unset)
    would get GLFW, which needs a display. EGL is therefore loaded directly.
    """
    if os.environ.get("MUJOCO_GL", "egl") == "egl":
        os.environ.setdefault("PYOPENGL_PLATFORM", "egl")
        from mujoco.egl import GLContext

        return GLContext
    from mujoco import gl_context

    return gl_context.GLContext  # type: ignore[attr-defined,no-any-return]


class CameraRenderer:
    """Renders a model's camera to RGB, planar metric depth and segmentation.

    Args:
        model: The compiled model (its ``vis.global_.offwidth/offheight`` must
            be at least ``width``/``height``).
        camera_id: The model camera to render.
        width: Image width [px].
        height: Image height [px].
    """

    def __init__(self, model: mujoco.MjModel, camera_id: int, width: int, height: int) -> None:
        self._model = model
        self._camera_id = camera_id
        self._width, self._height = width, height
        self._gl: object | None = None
        self._con: mujoco.MjrContext | None = None
        self._scene = mujoco.MjvScene(model, maxgeom=2000)
        self._option = mujoco.MjvOption()
        self._option.geomgroup[:] = 0
        self._option.geomgroup[0] = 1  # the Panda's visual meshes
        self._option.geomgroup[VISIBLE_GROUP] = 1
        self._camera = mujoco.MjvCamera()
        self._camera.type = mujoco.mjtCamera.mjCAMERA_FIXED
        self._camera.fixedcamid = camera_id
        self._rect = mujoco.MjrRect(0, 0, width, height)
        self._rgb = np.empty((height, width, 3), np.uint8)
        self._zbuf = np.empty((height, width), np.float32)

    def _ensure_context(self) -> mujoco.MjrContext:
        if self._con is None:
            gl = _gl_context_class()(self._width, self._height)
            gl.make_current()
            self._gl = gl
            self._con = mujoco.MjrContext(self._model, mujoco.mjtFontScale.mjFONTSCALE_100)
            mujoco.mjr_setBuffer(mujoco.mjtFramebuffer.mjFB_OFFSCREEN, self._con)
            self._con.readDepthMap = mujoco.mjtDepthMap.mjDEPTH_ZEROFAR
            _OPEN.add(self)
            # Exit handlers run last-registered first: re-registering after the GL
            # backend registered its own (EGL terminates its display) closes the
            # renderers while the display is still there.
            atexit.unregister(_close_open_renderers)
            atexit.register(_close_open_renderers)
        else:
            self._gl.make_current()  # type: ignore[union-attr]
        return self._con

    def _render(self, data: mujoco.MjData, segment: bool) -> mujoco.MjrContext:
        con = self._ensure_context()
        mujoco.mjv_updateScene(
            self._model,
            data,
            self._option,
            None,
            self._camera,
            mujoco.mjtCatBit.mjCAT_ALL,
            self._scene,
        )
        self._scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = False
        self._scene.flags[mujoco.mjtRndFlag.mjRND_SEGMENT] = segment
        self._scene.flags[mujoco.mjtRndFlag.mjRND_IDCOLOR] = segment
        mujoco.mjr_render(self._rect, self._scene, con)
        return con

    def rgbd(self, data: mujoco.MjData) -> tuple[NDArray[np.uint8], NDArray[np.float32]]:
        """One render pass: ``(rgb (H, W, 3) uint8, depth_m (H, W) float32)``.

        Depth is planar (distance along the optical axis) in metres; pixels that
        see no geometry get :data:`~d2a_bench.camera.NO_RETURN_DEPTH_M`.
        """
        con = self._render(data, segment=False)
        mujoco.mjr_readPixels(self._rgb, self._zbuf, self._rect, con)
        rgb = np.flipud(self._rgb).copy()
        depth = np.flipud(self._linear_depth(self._zbuf)).copy()
        return rgb, depth

    def geom_ids(self, data: mujoco.MjData) -> NDArray[np.int32]:
        """(H, W) id of the geom seen at each pixel, -1 where none."""
        con = self._render(data, segment=True)
        mujoco.mjr_readPixels(self._rgb, None, self._rect, con)
        seg = np.flipud(self._rgb).astype(np.int32)
        segid = seg[..., 0] + (seg[..., 1] << 8) + (seg[..., 2] << 16)  # 0 = background
        lut = np.full(self._scene.ngeom + 1, -1, np.int32)
        for i in range(self._scene.ngeom):
            g = self._scene.geoms[i]
            if g.segid >= 0 and g.objtype == mujoco.mjtObj.mjOBJ_GEOM:
                lut[g.segid + 1] = g.objid
        return lut[np.clip(segid, 0, self._scene.ngeom)]

    def _linear_depth(self, zbuf: NDArray[np.float32]) -> NDArray[np.float32]:
        # MuJoCo renders with reversed Z (1 at near, 0 at far); undo its
        # perspective projection in float64 to keep millimetre precision.
        extent = self._model.stat.extent
        znear = np.float32(self._model.vis.map.znear * extent)
        zfar = np.float32(self._model.vis.map.zfar * extent)
        c = -(zfar + znear) / (zfar - znear)
        d = -(np.float32(2) * zfar * znear) / (zfar - znear)
        c, d = np.float32(-0.5) * c - np.float32(0.5), np.float32(-0.5) * d
        with np.errstate(divide="ignore"):
            depth = float(d) / (zbuf.astype(np.float64) + float(c))
        # Nothing was drawn where the z-buffer holds its clear value (0 = the far plane).
        return np.where(zbuf > 0, np.minimum(depth, NO_RETURN_DEPTH_M), NO_RETURN_DEPTH_M).astype(np.float32)

    def close(self) -> None:
        """Frees the GL resources; the renderer can be used again afterwards."""
        if self._con is not None:
            self._gl.make_current()  # type: ignore[union-attr]
            self._con.free()
            self._gl.free()  # type: ignore[union-attr]
        self._con, self._gl = None, None
        _OPEN.discard(self)

    def __del__(self) -> None:
        # No module globals here: at interpreter exit they may already be None
        # (the renderers still open then were closed by _close_open_renderers).
        if self._con is None:
            return
        try:  # noqa: SIM105 - contextlib may be gone by now
            self.close()
        except Exception:
            pass


_OPEN: weakref.WeakSet[CameraRenderer] = weakref.WeakSet()
"""Renderers holding a GL context, closed at exit while the modules they need still exist."""


def _close_open_renderers() -> None:
    for renderer in list(_OPEN):
        renderer.close()
