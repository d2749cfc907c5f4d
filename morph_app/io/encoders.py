"""Qt-free encoders: image arrays to PNG sequences, GIF and MP4; the path as data.

Images are ``(H, W, 4)`` RGBA or ``(H, W, 3)`` RGB ``uint8`` arrays, all the same size, as
the gui's offscreen renderer produces them. Single files are written atomically (a failed
export leaves an earlier file untouched); nothing is overwritten unless ``overwrite``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from PIL import Image

from ..core.errors import InputError
from .animated_svg import write_animated_svg
from .atomic import atomic_target, atomic_write_text, check_output_file, is_stream
from .lottie import write_lottie
from .sequence import check_fps, check_times, write_frame_folder
from .svg_frames import write_svg_frames

__all__ = ["write_images", "write_png_sequence", "write_gif", "write_mp4", "write_svg_frames",
           "write_lottie", "write_animated_svg", "save_path_data", "check_images",
           "gif_durations"]

MIN_GIF_MS = 20  # browsers slow down anything shorter


def check_images(images) -> list[np.ndarray]:
    """Validate a non-empty list of equal-size ``uint8`` RGB/RGBA images."""
    imgs = [np.asarray(im) for im in images]
    if not imgs:
        raise InputError("there are no frames to write")
    first = imgs[0].shape
    for k, im in enumerate(imgs):
        if im.dtype != np.uint8 or im.ndim != 3 or im.shape[2] not in (3, 4):
            raise InputError(f"frame {k} must be an (H, W, 3|4) uint8 image, "
                             f"got {im.dtype} {im.shape}")
        if im.shape != first:
            raise InputError(f"frame {k} is {im.shape}, frame 0 is {first}")
    return imgs


def write_png_sequence(folder, images, *, times=None, fps: float = 25.0,
                       overwrite: bool = False, inputs=()) -> list[Path]:
    """``folder/frame_0000.png …`` plus ``folder/frames.json``.

    Written beside the earlier frames and swapped in at the end
    (:func:`~morph_app.io.sequence.write_frame_folder`); ``inputs`` are never replaced.
    Returns the frame paths followed by the ``frames.json`` path.
    """
    imgs = check_images(images)
    fps, times = check_fps(fps), check_times(times, len(imgs))

    def write(k: int, path: Path) -> None:
        Image.fromarray(imgs[k]).save(path, format="PNG")

    return write_frame_folder(folder, ".png", len(imgs), write, times=times, fps=fps,
                              size=(imgs[0].shape[1], imgs[0].shape[0]), overwrite=overwrite,
                              inputs=inputs)


def gif_durations(n: int, fps: float, *, pingpong: bool = False,
                  hold_end_s: float = 0.0) -> list[int]:
    """Per-frame GIF durations in ms (multiples of 10: GIF stores centiseconds).

    The hold is added to the target frame (the last, or the middle one with ping-pong)
    and, with ping-pong, to the source frame where the loop turns again.
    """
    base = max(MIN_GIF_MS, 10 * round(100.0 / fps))
    hold = 10 * round(100.0 * max(float(hold_end_s), 0.0))
    order = _order(n, pingpong)
    out = [base] * len(order)
    out[n - 1] += hold
    if pingpong and n > 1:
        out[0] += hold
    return out


def _order(n: int, pingpong: bool) -> list[int]:
    return list(range(n)) + (list(range(n - 2, 0, -1)) if pingpong else [])


def _to_palette(im: np.ndarray) -> Image.Image:
    """An RGB(A) frame as a palette image; index 255 is transparency when alpha < 128."""
    rgb = Image.fromarray(np.ascontiguousarray(im[..., :3]))
    pal = rgb.quantize(colors=255, method=Image.Quantize.FASTOCTREE, dither=Image.Dither.NONE)
    if im.shape[2] == 4 and np.any(im[..., 3] < 128):
        idx = np.array(pal)
        idx[im[..., 3] < 128] = 255
        palette = (pal.getpalette() or [])[: 255 * 3]
        palette += [0] * (768 - len(palette))
        pal = Image.fromarray(idx, mode="P")
        pal.putpalette(palette)
        pal.info["transparency"] = 255
    return pal


def write_gif(path, images, *, fps: float, pingpong: bool = False, hold_end_s: float = 0.0,
              overwrite: bool = False) -> Path:
    """An animated GIF that loops forever (Pillow).

    Durations are ``max(20 ms, 1000/fps)`` rounded to centiseconds; ``pingpong`` plays the
    frames forward then back; ``hold_end_s`` lingers on the target. Frames are disposed to
    the background, so transparent frames do not smear over each other.
    """
    imgs = check_images(images)
    fps = check_fps(fps)
    if not np.isfinite(hold_end_s) or hold_end_s < 0:
        raise InputError(f"hold_end_s must be >= 0, got {hold_end_s}")
    path = check_output_file(path, overwrite=overwrite)
    frames = [_to_palette(imgs[k]) for k in _order(len(imgs), pingpong)]
    durations = gif_durations(len(imgs), fps, pingpong=pingpong, hold_end_s=hold_end_s)
    with atomic_target(path) as tmp:
        frames[0].save(tmp, format="GIF", save_all=True, append_images=frames[1:],
                       duration=durations, loop=0, disposal=2, optimize=False)
    return path


def write_images(out, images, fmt: str, *, times=None, fps: float = 25.0,
                 pingpong: bool = False, hold_end_s: float = 0.0,
                 overwrite: bool = False) -> list[Path]:
    """``images`` as ``fmt``: "png" (a folder of frames, with ``frames.json``), "gif" or
    "mp4" (one file); returns the files written (the image exports of the geodesic and of
    shapes of several parts)."""
    if fmt == "png":
        return write_png_sequence(out, images, times=times, fps=fps, overwrite=overwrite)
    if fmt == "gif":
        return [write_gif(out, images, fps=fps, pingpong=pingpong, hold_end_s=hold_end_s,
                          overwrite=overwrite)]
    return [write_mp4(out, images, fps=fps, pingpong=pingpong, hold_end_s=hold_end_s,
                      overwrite=overwrite)]


def write_mp4(path, images, *, fps: float, pingpong: bool = False, hold_end_s: float = 0.0,
              overwrite: bool = False) -> Path:
    """An H.264 MP4 (yuv420p) through imageio-ffmpeg's bundled ffmpeg.

    Odd sizes are padded to even ones (yuv420p needs them) by repeating the edge pixels;
    RGBA frames are composited over white (MP4 has no alpha).
    """
    imgs = check_images(images)
    fps = check_fps(fps)
    path = check_output_file(path, overwrite=overwrite)
    order = _order(len(imgs), pingpong) + [len(imgs) - 1] * int(round(hold_end_s * fps))
    h, w = imgs[0].shape[:2]
    hp, wp = h + h % 2, w + w % 2

    def frames():
        for k in order:
            rgb = np.pad(_over_white(imgs[k]), ((0, hp - h), (0, wp - w), (0, 0)), mode="edge")
            yield np.ascontiguousarray(rgb).tobytes()

    with atomic_target(path) as tmp:
        _run_ffmpeg(tmp, path, (wp, hp), fps, frames())
    return path


def _ffmpeg_command(out: Path, size: tuple[int, int], fps: float) -> list[str]:
    """H.264 yuv420p from raw RGB frames on stdin (imageio-ffmpeg's settings, quality 5)."""
    from fractions import Fraction

    import imageio_ffmpeg

    rate = str(Fraction(fps).limit_denominator())
    return [imageio_ffmpeg.get_ffmpeg_exe(), "-y", "-nostdin", "-loglevel", "error",
            "-f", "rawvideo", "-vcodec", "rawvideo", "-s", f"{size[0]}x{size[1]}",
            "-pix_fmt", "rgb24", "-r", rate, "-i", "-", "-an", "-vcodec", "libx264",
            "-pix_fmt", "yuv420p", "-crf", "25", "-movflags", "+faststart", "-f", "mp4",
            str(out)]


def _run_ffmpeg(out: Path, shown: Path, size: tuple[int, int], fps: float, frames) -> None:
    """Encode ``frames`` (bytes) to ``out``; ffmpeg's failure is an :class:`InputError`.

    ffmpeg's exit status, a pipe it closed early and an empty result all count as failures
    (a full disk, a FIFO ffmpeg cannot seek in), reported with ffmpeg's own last words and
    the destination ``shown``; the caller's :func:`atomic_target` then keeps the old file.
    """
    import subprocess
    import tempfile

    with tempfile.TemporaryFile() as log:
        proc = subprocess.Popen(_ffmpeg_command(out, size, fps), stdin=subprocess.PIPE,
                                stdout=subprocess.DEVNULL, stderr=log)
        stdin = proc.stdin
        assert stdin is not None  # stdin=PIPE
        try:
            try:
                for chunk in frames:
                    stdin.write(chunk)
                stdin.close()
            except BrokenPipeError:  # ffmpeg stopped reading: its status says why
                pass
            code = proc.wait()
        finally:
            if proc.poll() is None:  # interrupted: no ffmpeg left behind
                proc.kill()
                proc.wait()
            if proc.stdin and not proc.stdin.closed:
                try:
                    proc.stdin.close()
                except BrokenPipeError:
                    pass
        log.seek(0)
        words = " ".join(log.read().decode("utf-8", "replace").split())[-300:]
    if code != 0:
        raise InputError(f"{shown}: ffmpeg failed (exit status {code}"
                         + (f": {words}" if words else "") + "); nothing was replaced")
    try:
        empty = out.is_file() and out.stat().st_size == 0
    except OSError:
        empty = not is_stream(out)
    if empty:
        raise InputError(f"{shown}: ffmpeg wrote nothing; nothing was replaced")


def _over_white(im: np.ndarray) -> np.ndarray:
    if im.shape[2] == 3:
        return im
    a = im[..., 3:4].astype(np.float32) / 255.0
    return np.round(im[..., :3] * a + 255.0 * (1.0 - a)).astype(np.uint8)


def save_path_data(path, frames, *, overwrite: bool = False) -> Path:
    """The path as data: ``.npy`` ``(K, n, d)`` or ``.csv`` (frame, point, x, y[, z…])."""
    from .frame_geometry import check_frames

    arr = check_frames(frames, need_2d=False)
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in (".npy", ".csv"):
        raise InputError(f"{path}: path data is written as .npy or .csv, not {suffix!r}")
    check_output_file(path, overwrite=overwrite)
    if suffix == ".npy":
        with atomic_target(path) as tmp, open(tmp, "wb") as fh:
            np.save(fh, arr, allow_pickle=False)
        return path
    k, n, d = arr.shape
    cols = ["x", "y", "z"][:d] if d <= 3 else [f"x{j}" for j in range(d)]
    idx = np.indices((k, n)).reshape(2, -1).T
    lines = [",".join(["frame", "point", *cols])]
    lines += [f"{f},{p}," + ",".join(repr(float(v)) for v in row)
              for (f, p), row in zip(idx.tolist(), arr.reshape(-1, d).tolist(), strict=True)]
    atomic_write_text(path, "\n".join(lines) + "\n")
    return path
