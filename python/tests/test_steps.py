"""Progress, cancellation, Ctrl-C, threads and memory: a renderer stays usable and correct."""

import _thread
import os
import threading
import time

import numpy as np
import pytest

import pathwave


def settings(**extra):
    return dict(spp=16, width=32, height=32, aovs=(), **extra)


def test_progress_reaches_the_total(cornell, backend):
    heard = []
    img = pathwave.Renderer(cornell, backend=backend).render(
        on_progress=lambda done, total: heard.append((done, total)), **settings())
    total = 16 * 32 * 32
    assert heard[0] == (0, total) and heard[-1] == (total, total)
    assert all(a[0] <= b[0] for a, b in zip(heard, heard[1:]))
    assert img.stats["ending"] == "finished"


def test_cancel_from_the_callback_then_render_again(cornell, backend):
    r = pathwave.Renderer(cornell, backend=backend)
    want = pathwave.Renderer(cornell, backend=backend).render(**settings())

    def stop(done, total):
        raise RuntimeError("stop here")

    with pytest.raises(RuntimeError, match="stop here"):
        r.render(on_progress=stop, **settings())
    assert np.array_equal(r.render(**settings()).sums, want.sums)
    # Returning True stops early with the samples done so far: a part of the render.
    calls = []

    def enough(done, total):
        calls.append(done)
        return len(calls) >= 2

    part = r.render(on_progress=enough, **settings())
    start, end = part.samples
    assert start == 0 and 0 < end < 16 and part.stats["ending"] == "interrupted"
    rest = r.render(samples=(end, 16), **settings())
    assert np.array_equal(pathwave.merge([part, rest]).sums, want.sums)
    assert np.array_equal(r.render(**settings()).sums, want.sums)


def test_ctrl_c_raises_keyboard_interrupt_and_the_renderer_goes_on(cornell, backend):
    r = pathwave.Renderer(cornell, backend=backend)
    want = r.render(**settings())

    def press_ctrl_c(done, total):
        _thread.interrupt_main()

    with pytest.raises(KeyboardInterrupt):
        r.render(on_progress=press_ctrl_c, **settings())
    assert np.array_equal(r.render(**settings()).sums, want.sums)


def test_ctrl_c_from_outside_within_a_step(cornell):
    # A render of several seconds; Ctrl-C lands within one step (steps aim at 1 s).
    r = pathwave.Renderer(cornell, backend="cpu")
    timer = threading.Timer(0.5, _thread.interrupt_main)
    start = time.perf_counter()
    timer.start()
    with pytest.raises(KeyboardInterrupt):
        r.render(spp=4096, width=64, height=64, aovs=())
    waited = time.perf_counter() - start
    timer.join()
    assert waited < 0.5 + 3.0, waited


def test_two_threads_on_one_renderer(cornell, backend):
    r = pathwave.Renderer(cornell, backend=backend)
    want = r.render(**settings())
    results, errors = [], []

    def work(seed):
        try:
            for _ in range(3):
                results.append((seed, r.render(seed=seed, **settings()).sums))
        except Exception as e:  # noqa: BLE001 (reported below)
            errors.append(e)

    threads = [threading.Thread(target=work, args=(s,)) for s in (0, 5)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors and len(results) == 6
    zeros = [s for k, s in results if k == 0]
    fives = [s for k, s in results if k == 5]
    assert all(np.array_equal(s, want.sums) for s in zeros)
    assert all(np.array_equal(s, fives[0]) for s in fives)
    assert not np.array_equal(zeros[0], fives[0])


def test_the_second_render_compiles_and_uploads_nothing(cornell, vulkan):
    r = pathwave.Renderer(cornell, backend=vulkan)
    first = r.render(spp=1, width=64, height=64).stats["gpu"]
    second = r.render(spp=1, width=64, height=64, seed=3,
                      camera=pathwave.Camera.look_at((0.2, 0, 3.9), (0, 0, 0))).stats["gpu"]
    assert first["compile_seconds"] > 0 and first["upload_seconds"] > 0
    assert second["compile_seconds"] == 0 and second["upload_seconds"] == 0


def rss_bytes():
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")


@pytest.mark.skipif(not os.path.exists("/proc/self/statm"), reason="needs Linux's /proc")
def test_200_renders_do_not_grow_memory(cornell):
    r = pathwave.Renderer(cornell)
    for _ in range(10):
        r.render(spp=1, width=32, height=32)
    after_10 = rss_bytes()
    for i in range(190):
        img = r.render(spp=1, width=32, height=32, seed=i % 7)
        img.rgb, img.aov("albedo"), img.stats, img.sums
    after_200 = rss_bytes()
    assert after_200 <= 1.10 * after_10, (after_10, after_200)
