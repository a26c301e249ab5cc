"""Grains as shaded spheres, rendered by OVITO's software ray tracer (Tachyon): no GPU, no display.

``ovito_views`` renders one snapshot seen along the drum axis and from the side, each to an RGB
array whose pixels cover a given rectangle in m (orthographic views), for ``bandsim.plots``'s
3-D figure to frame with axes and a legend. OVITO (PyPI ``ovito``) needs a Vulkan loader even for
its software renderer (Debian: libvulkan1 and mesa-vulkan-drivers, whose lavapipe needs no GPU);
without OVITO or that loader, ``RendererUnavailable`` says so and the figure is drawn by
matplotlib instead. Reads nothing of the engine.
"""

from __future__ import annotations

import tempfile
from pathlib import Path

import numpy as np

__all__ = ["VIEWS", "RendererUnavailable", "ovito_version", "ovito_views"]

# camera looking along -z (from the right cap: x to the right, y up) and along +x (z to the right, y up)
VIEWS = {"axis": {"camera_dir": (0.0, 0.0, -1.0), "u": 0, "v": 1},
         "side": {"camera_dir": (1.0, 0.0, 0.0), "u": 2, "v": 1}}


class RendererUnavailable(RuntimeError):
    """OVITO cannot render here (not installed, or no Vulkan loader)."""


def ovito_version() -> str | None:
    try:
        import ovito
    except ImportError:
        return None
    return ovito.version_string


def _rgb(hex_colour: str) -> tuple[float, float, float]:
    h = hex_colour.lstrip("#")
    return tuple(int(h[k:k + 2], 16) / 255.0 for k in (0, 2, 4))


def ovito_views(positions, radius, species, rects: dict, colours=("#e8a33d", "#2b5fa8"),
                height_px: int = 480, antialiasing_samples: int = 4) -> dict:
    """{view: RGB float array (H, W, 3)} of the grains (positions (n, 3) m, radius (n,) m,
    species (n,) 0 small / 1 large, coloured by ``colours``) seen orthographically in each view of
    ``rects`` ({"axis" | "side": (u0, u1, v0, v1) in m, the rectangle the image covers}).

    Tachyon with direct light and antialiasing, no ambient occlusion (it costs 4x the time, 13 s
    instead of 3 s per 800 x 600 view of 13,000 grains on one core here, for a picture of the
    same grains). RendererUnavailable when OVITO is missing or cannot render."""
    try:
        from ovito.data import DataCollection, ParticleType
        from ovito.pipeline import Pipeline, StaticSource
        from ovito.vis import TachyonRenderer, Viewport
    except ImportError as exc:
        raise RendererUnavailable(f"OVITO is not installed ({exc})") from None
    import matplotlib.image as mpimg

    positions = np.asarray(positions, dtype=float)
    data = DataCollection()
    particles = data.create_particles(count=len(positions))
    particles.create_property("Position", data=positions)
    particles.create_property("Radius", data=np.asarray(radius, dtype=float))
    types = particles.create_property("Particle Type", data=np.asarray(species, dtype=np.int32) + 1)
    for k, (name, colour) in enumerate(zip(("S", "L"), colours)):
        types.types.append(ParticleType(id=k + 1, name=name, color=_rgb(colour)))
    pipeline = Pipeline(source=StaticSource(data=data))
    pipeline.add_to_scene()
    renderer = TachyonRenderer(ambient_occlusion=False, antialiasing=antialiasing_samples > 1,
                               antialiasing_samples=max(1, antialiasing_samples))
    images = {}
    try:
        with tempfile.TemporaryDirectory() as tmp:
            for name, (u0, u1, v0, v1) in rects.items():
                view = VIEWS[name]
                centre = np.zeros(3)
                centre[view["u"]], centre[view["v"]] = (u0 + u1) / 2, (v0 + v1) / 2
                centre[3 - view["u"] - view["v"]] = positions[:, 3 - view["u"] - view["v"]].mean()
                # an orthographic OVITO viewport shows +-fov vertically about its camera position
                vp = Viewport(type=Viewport.Type.Ortho, camera_dir=view["camera_dir"], camera_up=(0.0, 1.0, 0.0),
                              camera_pos=tuple(centre), fov=(v1 - v0) / 2)
                size = (max(16, int(round(height_px * (u1 - u0) / (v1 - v0)))), int(height_px))
                png = Path(tmp) / f"{name}.png"
                try:
                    vp.render_image(size=size, filename=str(png), background=(1.0, 1.0, 1.0), renderer=renderer)
                except RuntimeError as exc:
                    if "vulkan" in str(exc).lower():
                        raise RendererUnavailable(f"OVITO cannot render: {str(exc).splitlines()[0]}") from None
                    raise
                images[name] = mpimg.imread(png)[..., :3]
    finally:
        pipeline.remove_from_scene()
    return images
