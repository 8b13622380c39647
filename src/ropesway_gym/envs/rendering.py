"""Drawing ``RopeSway-v0`` with pygame: the shaft, the swaying rope, the car, the damper and the sensors.

pygame is imported when a :class:`RopeRenderer` is built, not when ``ropesway_gym`` is imported; install it
with ``pip install "ropesway_gym[render]"``. ``"rgb_array"`` frames are drawn on an off-screen surface and
need no display; ``"human"`` opens a window.

The picture is a portrait section of the building, machine room at the top (rope end ``y = 0``) and the
parked car at the bottom (``y = l``). With a moving car (``scenario="car_trip"``) the section is the building's
height ``H``, the car is drawn at its current ``y = l(t)`` with its length and speed beside it, the shaft goes on
below it, and the car floor moves with the building's mode at the car's height. The rope is drawn at its absolute
displacement
``u(y) = w(y) + (1 - y / l) f1 + (y / l) f2``; the building's walls move with ``f1 sin(pi (H - y) / (2 H))``,
which is ``f1`` at the machine room and ``f2`` at the car. Horizontal displacements are exaggerated with a
fixed scale (``PX_PER_M``, shown by the "1 m" bar), so that +-3 m of sway fills most of the shaft. The
damper, ``l_dp`` above the car, is drawn in an exaggerated bottom band of the shaft, coloured and sized by
its applied damping on the action's log scale (grey when off).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium.error import DependencyNotInstalled
from numpy.typing import NDArray

from ropesway_gym.params import RopeParams

#: Frame size (width, height) in pixels: a portrait section of the building.
SCREEN_SIZE = (400, 600)
#: Horizontal scale, pixels per metre of displacement: +-3 m spans 300 of the 400 pixels.
PX_PER_M = 50.0
#: Half the shaft's inner width, in metres of (exaggerated) displacement.
SHAFT_HALF_WIDTH_M = 3.5
#: Number of points of the rope's polyline.
N_ROPE_POINTS = 101

# Vertical layout (pixels from the top).
_HEADER_BOTTOM = 50  # text and legend above this
_ROPE_TOP = 100  # y = 0, where the rope leaves the sheave
_CAR_TOP = 540  # y = l
_DAMPER_BAND = 30  # pixels between the damper's attachment (y = l - l_dp) and the car top
_CAR_HEIGHT = 38
_GROUND = 586
_WALL = 12  # wall thickness

_SKY = (226, 236, 245)
_SHAFT = (246, 244, 238)
_CONCRETE = (128, 128, 134)
_CONCRETE_DARK = (88, 88, 96)
_ROPE = (25, 45, 110)
_CAR = (60, 110, 160)
_CAR_DARK = (30, 60, 95)
_GROUND_COLOUR = (110, 95, 75)
_TEXT = (20, 20, 20)
_OFF = (150, 150, 150)
_SENSOR = (200, 30, 30)
_BEAM = (240, 150, 150)

_DEPENDENCY_MESSAGE = 'pygame is not installed, run `pip install "ropesway_gym[render]"`'


def _import_pygame() -> Any:
    try:
        import pygame
    except ImportError as e:
        raise DependencyNotInstalled(_DEPENDENCY_MESSAGE) from e
    return pygame


def damper_colour(level: float) -> tuple[int, int, int]:
    """Colour of the damper for ``level`` in [0, 1] (the action's log scale): grey at 0, yellow to red above.

    >>> damper_colour(0.0), damper_colour(1.0)
    ((150, 150, 150), (215, 25, 25))
    """
    if not level > 0:
        return _OFF
    s = min(float(level), 1.0)
    yellow, red = np.array([250, 205, 20]), np.array([215, 25, 25])
    return tuple(round(c) for c in yellow + s * (red - yellow))  # type: ignore[return-value]


def format_damping(U: float) -> str:
    """Damping in kN s/m with three significant figures where they fit.

    >>> format_damping(0.0), format_damping(987.0), format_damping(40.0e3), format_damping(1.0e6)
    ('0.00', '0.99', '40.0', '1000')
    """
    k = U / 1.0e3
    if k >= 100:
        return f"{k:.0f}"
    if k >= 10:
        return f"{k:.1f}"
    return f"{k:.2f}"


class RopeRenderer:
    """Draws a :class:`~ropesway_gym.envs.rope_sway.RopeSwayEnv` (see the module docstring).

    Args:
        params: the rope's parameters (length ``l``, damper height ``l_dp``, building height ``H``).
        render_mode: ``"rgb_array"`` (frames returned by :meth:`draw`) or ``"human"`` (a window).
        fps: frames per second of the ``"human"`` window's clock.
        moving: the env's car moves (its plant a :class:`~ropesway_gym.physics.moving_plant.TripPlant`).

    Raises:
        gymnasium.error.DependencyNotInstalled: pygame is missing.
    """

    def __init__(self, params: RopeParams, render_mode: str, fps: int, moving: bool = False) -> None:
        if render_mode not in ("rgb_array", "human"):
            raise ValueError(f"render_mode={render_mode!r} is not allowed: render_mode must be 'rgb_array' or 'human'")
        self.pygame = _import_pygame()
        self.params = params
        self.render_mode = render_mode
        self.fps = int(fps)
        self.moving = bool(moving)
        self.width, self.height = SCREEN_SIZE
        self.x_centre = self.width / 2.0
        self.surf = self.pygame.Surface(SCREEN_SIZE)
        self.screen: Any = None
        self.clock: Any = None
        if render_mode == "human":
            self.pygame.display.init()
            self.pygame.display.set_caption("RopeSway-v0")
            self.screen = self.pygame.display.set_mode(SCREEN_SIZE)
            self.clock = self.pygame.time.Clock()
        self.font: Any = None
        self.small_font: Any = None
        try:
            self.pygame.font.init()
            self.font = self.pygame.font.Font(None, 22)
            self.small_font = self.pygame.font.Font(None, 17)
        except Exception:  # no SDL_ttf or no default font: draw without text
            self.font = self.small_font = None
        #: The height the section shows below the machine room (m): the rope's, or the building's with a moving car.
        self.l_view = params.H if self.moving else params.l
        self.set_length(params.l)

    def set_length(self, l: float) -> None:
        """Lay the picture out for a rope of length ``l`` (m): the car's row, the points along the rope (m from the
        machine room, the damper's attachment ``y_d = l - l_dp`` among them) and the exaggeration."""
        p = self.params
        self.l = l = float(np.clip(np.nan_to_num(l, nan=p.l), 2 * p.l_dp, self.l_view))
        #: Screen row of the car's top (``y = l``): the section's bottom row for a parked car.
        self.car_px = _ROPE_TOP + (l / self.l_view) * (_CAR_TOP - _ROPE_TOP)
        self.y_d = l - p.l_dp
        self.rope_y = np.union1d(np.linspace(0.0, l, N_ROPE_POINTS), [self.y_d])
        #: Vertical exaggeration of the horizontal displacements (horizontal over vertical px per m).
        self.exaggeration = PX_PER_M / ((self.car_px - _DAMPER_BAND - _ROPE_TOP) / self.y_d)

    # ------------------------------------------------------------------ coordinates
    def x_px(self, u: Any) -> Any:
        """Screen x of a horizontal displacement ``u`` (m), kept within a margin of the frame."""
        x = self.x_centre + PX_PER_M * np.nan_to_num(np.asarray(u, dtype=float), nan=0.0)
        return np.clip(x, -self.width, 2 * self.width)

    def y_px(self, y: Any) -> Any:
        """Screen y of a height ``y`` (m below the machine room), with the damper band exaggerated; below the car (a
        moving car's shaft) at the section's scale."""
        y = np.asarray(y, dtype=float)
        p = self.params
        top = _ROPE_TOP + (y / self.y_d) * (self.car_px - _DAMPER_BAND - _ROPE_TOP)
        band = self.car_px - _DAMPER_BAND + (y - self.y_d) / p.l_dp * _DAMPER_BAND
        below = self.car_px + (y - self.l) / max(self.l_view - self.l, 1e-9) * (_CAR_TOP - self.car_px)
        return np.where(y <= self.y_d, top, np.where(y <= self.l, band, below))

    def building_offset(self, y: Any, f1: float) -> Any:
        """Building displacement (m) at ``y`` for a machine-room displacement ``f1``: ``f1 sin(pi (H - y) / (2 H))``."""
        H = self.params.H
        return f1 * np.sin(np.pi * (H - np.asarray(y, dtype=float)) / (2.0 * H))

    # ------------------------------------------------------------------ drawing
    def draw(self, env: Any) -> NDArray[np.uint8] | None:
        """Draw the env's current state; the frame ``(H, W, 3)`` uint8 for ``"rgb_array"``, else ``None``."""
        pg = self.pygame
        p = self.params
        q = np.nan_to_num(np.asarray(env.plant.q, dtype=float), nan=0.0, posinf=0.0, neginf=0.0)
        if self.moving:
            l, l_dot = (float(v) for v in env.plant.kinematics()[0, :2])
            t = float(env.plant.t[0])
            self.set_length(l)
            f1 = float(np.nan_to_num(env.plant.roof()[0]))
            f2 = float(self.building_offset(self.l, f1))
        else:
            t = float(env.plant.t)
            f1 = float(np.nan_to_num(env.plant.disturbance(t)[0]))
            f2 = f1 * p.f2_ratio
        U = float(np.nan_to_num(env.core.last_U[0]))
        level = float((env.mapping.to_action(U) + 1.0) / 2.0) if U > 0 else 0.0

        s = self.surf
        s.fill(_SKY)
        self._draw_building(s, f1)
        self._draw_sensors(s, env, q, f1, f2)
        rope_x = self._draw_rope(s, env, q, f1, f2)
        car_x = float(self.x_px(f2))
        self._draw_car(s, car_x)
        if self.moving:
            self._text(s, self.small_font, f"l = {self.l:.0f} m", (round(car_x) + 80, round(self.car_px) + 4))
            self._text(s, self.small_font, f"v = {l_dot:+.1f} m/s", (round(car_x) + 80, round(self.car_px) + 20))
        self._draw_damper(s, car_x, rope_x, level)
        self._draw_header(s, t, U, level)

        if self.render_mode == "human":
            pg.event.pump()
            self.screen.blit(s, (0, 0))
            pg.display.flip()
            self.clock.tick(self.fps)
            return None
        return np.ascontiguousarray(np.transpose(pg.surfarray.array3d(s), (1, 0, 2)), dtype=np.uint8)

    def _draw_building(self, s: Any, f1: float) -> None:
        pg = self.pygame
        ys = np.linspace(0.0, self.l_view, 40 if not self.moving else 80)
        if self.moving:  # the car's row and the damper band are corners of the walls' polyline
            ys = np.union1d(ys, [self.y_d, self.l])
        off = self.building_offset(ys, f1)
        py = self.y_px(ys)
        half = SHAFT_HALF_WIDTH_M
        inner_l, inner_r = self.x_px(off - half), self.x_px(off + half)
        top, bottom = _ROPE_TOP - 44, _GROUND
        # Shaft interior, down to the pit.
        shaft = [(inner_l[0], top), *zip(inner_l, py, strict=True), (inner_l[-1], bottom)]
        shaft += [(inner_r[-1], bottom), *zip(inner_r[::-1], py[::-1], strict=True), (inner_r[0], top)]
        pg.draw.polygon(s, _SHAFT, shaft)
        # Walls: the building bends with the machine room's displacement.
        for inner, sign in ((inner_l, -1.0), (inner_r, 1.0)):
            outer = inner + sign * _WALL
            wall = [(inner[0], top), *zip(inner, py, strict=True), (inner[-1], bottom), (outer[-1], bottom)]
            wall += [*zip(outer[::-1], py[::-1], strict=True), (outer[0], top)]
            pg.draw.polygon(s, _CONCRETE, wall)
            pg.draw.lines(
                s, _CONCRETE_DARK, False, [(inner[0], top), *zip(inner, py, strict=True), (inner[-1], bottom)], 1
            )
        # Machine room: a box on the top of the shaft with the traction sheave, moving with f1.
        x0 = float(self.x_px(f1))
        room = pg.Rect(0, 0, 2 * half * PX_PER_M + 2 * _WALL, 48)
        room.midbottom = (round(float(self.x_px(self.building_offset(0.0, f1)))), _ROPE_TOP - 4)
        pg.draw.rect(s, _CONCRETE_DARK, room)
        pg.draw.rect(s, (205, 205, 200), room.inflate(-8, -8))
        self._text(s, self.small_font, "machine room", (room.left + 10, room.top + 8))
        r = 14
        centre = (round(x0 - r), _ROPE_TOP - 4 - r - 4)
        motor = pg.Rect(0, 0, 34, 22)
        motor.midright = (centre[0] - r - 6, centre[1])
        pg.draw.rect(s, (80, 120, 80), motor, border_radius=3)
        pg.draw.line(s, _CONCRETE_DARK, motor.midright, centre, 4)
        pg.draw.circle(s, (70, 70, 70), centre, r)
        pg.draw.circle(s, (170, 170, 170), centre, r - 4)
        pg.draw.circle(s, (70, 70, 70), centre, 3)
        pg.draw.line(s, _ROPE, (round(x0), centre[1]), (round(x0), _ROPE_TOP), 3)
        # Floor of the machine room (the rope passes through a hole) and ground at the bottom.
        pg.draw.rect(s, _GROUND_COLOUR, pg.Rect(0, _GROUND, self.width, self.height - _GROUND))

    def _absolute_sway(self, env: Any, q: NDArray[np.float64], y: Any, f1: float, f2: float) -> Any:
        y = np.asarray(y, dtype=float)
        if self.moving:
            w = np.nan_to_num(env.plant.sway(y / self.l)[0], nan=0.0, posinf=0.0, neginf=0.0)
        else:
            w = np.nan_to_num(env.model.sway(q, y), nan=0.0)
        return w + (1.0 - y / self.l) * f1 + (y / self.l) * f2

    def _draw_rope(self, s: Any, env: Any, q: NDArray[np.float64], f1: float, f2: float) -> float:
        """Draw the rope; return the screen x of its damper attachment point."""
        u = self._absolute_sway(env, q, self.rope_y, f1, f2)
        # The rope cannot go through the walls: clip the drawing to the shaft.
        half = SHAFT_HALF_WIDTH_M - 0.05
        off = self.building_offset(self.rope_y, f1)
        u = np.clip(u, off - half, off + half)
        points = list(zip(self.x_px(u).tolist(), self.y_px(self.rope_y).tolist(), strict=True))
        self.pygame.draw.lines(s, _ROPE, False, points, 3)
        return float(self.x_px(u[np.searchsorted(self.rope_y, self.y_d)]))

    def _draw_car(self, s: Any, car_x: float) -> None:
        pg = self.pygame
        car = pg.Rect(0, 0, 150, _CAR_HEIGHT)
        car.midtop = (round(car_x), round(self.car_px))
        pg.draw.rect(s, _CAR, car, border_radius=3)
        pg.draw.rect(s, _CAR_DARK, car, 2, border_radius=3)
        door = pg.Rect(0, 0, 44, _CAR_HEIGHT - 10)
        door.midbottom = car.midbottom
        pg.draw.rect(s, _CAR_DARK, door)
        pg.draw.line(s, _CAR, door.midtop, door.midbottom, 1)
        self._text(s, self.small_font, "car", (car.left + 8, car.centery), "midleft", (235, 240, 250))
        # Hitch of the rope on the car top.
        pg.draw.circle(s, _CAR_DARK, car.midtop, 4)

    def _draw_damper(self, s: Any, car_x: float, rope_x: float, level: float) -> None:
        """A dashpot on a post standing on the car, acting horizontally on the rope at ``y_d``."""
        pg = self.pygame
        colour = damper_colour(level)
        y_d = round(float(self.y_px(self.y_d)))
        post_x = round(car_x) - 56
        pg.draw.line(s, _CAR_DARK, (post_x, round(self.car_px)), (post_x, y_d - 10), 4)
        size = 8 + round(10 * level)  # the cylinder grows with the damping
        cyl = pg.Rect(0, 0, 30, size)
        cyl.midleft = (post_x, y_d)
        rod_end = round(rope_x) - 4
        pg.draw.line(s, (60, 60, 60), (cyl.right - 6, y_d), (max(rod_end, cyl.right), y_d), 3)
        pg.draw.rect(s, colour, cyl, border_radius=2)
        pg.draw.rect(s, (40, 40, 40), cyl, 1, border_radius=2)
        self._text(s, self.small_font, "damper", (post_x - 4, y_d), "midright")
        # Clamp on the rope.
        pg.draw.circle(s, (40, 40, 40), (round(rope_x), y_d), 5, 2)

    def _draw_sensors(self, s: Any, env: Any, q: NDArray[np.float64], f1: float, f2: float) -> None:
        """Laser heads on the left wall at the sensors' heights, each with a beam to the rope."""
        pg = self.pygame
        ys = np.asarray(env.core.sensor_xi * self.l if self.moving else env.sensor_y, dtype=float)
        if ys.size == 0:
            return
        wall_x = self.x_px(self.building_offset(ys, f1) - SHAFT_HALF_WIDTH_M)
        rope_x = self.x_px(self._absolute_sway(env, q, ys, f1, f2))
        last_label = -np.inf
        for wx, rx, y, y_m in zip(wall_x.tolist(), rope_x.tolist(), self.y_px(ys).tolist(), ys.tolist(), strict=True):
            pg.draw.line(s, _BEAM, (wx + 8, y), (max(rx, wx + 8), y), 1)
            head = pg.Rect(0, 0, 10, 8)
            head.midleft = (round(wx), round(y))
            pg.draw.rect(s, _SENSOR, head)
            if y - last_label >= 14:  # labels that would overlap (a short moving rope) are left out
                self._text(s, self.small_font, f"y = {y_m:.4g} m", (round(wx) + 4, round(y) - 5), "bottomleft")
                last_label = y

    def _text(
        self, s: Any, font: Any, text: str, pos: tuple[int, int], anchor: str = "topleft", colour: Any = _TEXT
    ) -> Any:
        if font is None:
            return None
        img = font.render(text, True, colour)
        rect = img.get_rect(**{anchor: pos})
        s.blit(img, rect)
        return rect

    def _draw_header(self, s: Any, t: float, U: float, level: float) -> None:
        pg = self.pygame
        pg.draw.rect(s, (250, 250, 250), pg.Rect(0, 0, self.width, _HEADER_BOTTOM))
        pg.draw.line(s, _CONCRETE_DARK, (0, _HEADER_BOTTOM), (self.width, _HEADER_BOTTOM), 1)
        self._text(s, self.font, f"t = {t:.1f} s", (8, 6))
        self._text(s, self.font, f"U = {format_damping(U)} kN s/m", (self.width - 130, 6), "topright")
        # Damping gauge on the action's log scale.
        gauge = pg.Rect(self.width - 118, 8, 108, 12)
        pg.draw.rect(s, (225, 225, 225), gauge)
        if level > 0:
            fill = gauge.copy()
            fill.width = max(1, round(gauge.width * level))
            pg.draw.rect(s, damper_colour(level), fill)
        pg.draw.rect(s, (60, 60, 60), gauge, 1)
        # Scale bar of the exaggerated horizontal displacements.
        x0, y0 = 10, 36
        x1 = x0 + round(PX_PER_M)
        pg.draw.line(s, _TEXT, (x0, y0), (x1, y0), 2)
        pg.draw.line(s, _TEXT, (x0, y0 - 5), (x0, y0 + 5), 2)
        pg.draw.line(s, _TEXT, (x1, y0 - 5), (x1, y0 + 5), 2)
        self._text(s, self.small_font, "1 m", (x1 + 6, y0), "midleft")
        self._text(s, self.small_font, f"sway x{self.exaggeration:.0f}", (x1 + 36, y0), "midleft")
        self._text(s, self.small_font, "log U (0 to c_max)", (self.width - 10, y0), "midright")

    def close(self) -> None:
        """Close the window (``"human"``)."""
        if self.screen is not None:
            self.pygame.display.quit()
            self.screen = None


__all__ = ["PX_PER_M", "SCREEN_SIZE", "RopeRenderer", "damper_colour", "format_damping"]
