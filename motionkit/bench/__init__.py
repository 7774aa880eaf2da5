"""Benchmarks anyone can run, one module a ``motionkit bench`` command (engine, bus, play,
moves, retime, preview, live, emulator), with the lines they run on (:mod:`.wire`), what the
machine does beside them (:mod:`.machine`) and one way to report (:mod:`.report`).

Every figure is printed beside a reference measured in the same run on the same machine, and
as a ratio, so a loaded or slow machine shifts both sides alike.
"""
