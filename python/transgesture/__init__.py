"""transgesture: co-speech gestures (BVH motion) from speech audio.

The compiled extension ``_transgesture`` does the work; this package re-exports it.
Type stubs with the documentation of every function: ``__init__.pyi``.

    import transgesture as tg
    gen = tg.Generator.load("model.safetensors")
    out = gen.generate("speech.wav")      # or gen.generate(samples, rate=16000)
    out.frames                            # float64 [frames, channels], BVH values
    out.to_bvh("gesture.bvh")

Library errors are raised as ``transgesture.Error`` (a RuntimeError) carrying the library's
message; wrong argument types/dtypes are TypeError, wrong shapes or values ValueError.
"""
from ._transgesture import (  # noqa: F401
    Bvh,
    Error,
    Generator,
    Result,
    Stream,
    __version__,
    average_acceleration,
    average_jerk,
    evaluate,
    evaluate_bvh,
    expmap_stats,
    expmaps,
    format_bvh,
    from_expmaps,
    hellinger_distance,
    joint_set,
    joint_speeds,
    mfcc,
    parse_bvh,
    positions,
    read_bvh,
    write_bvh,
)

__all__ = [
    "Bvh", "Error", "Generator", "Result", "Stream", "average_acceleration", "average_jerk",
    "evaluate", "evaluate_bvh", "expmap_stats", "expmaps", "format_bvh", "from_expmaps",
    "hellinger_distance", "joint_set", "joint_speeds", "mfcc", "parse_bvh", "positions",
    "read_bvh", "write_bvh",
]
