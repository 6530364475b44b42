"""A fluent extractor in Python: `Near(a, b)` for every ordered pair of distinct objects whose
centres are closer than the `threshold` setting (metres, default 1.0). The Rust example of
docs/plugins.md, line for line, built into a component by componentize-py against wit/."""

import math

from componentize_py_types import Err
from wit_world import exports
from wit_world.imports import log
from wit_world.imports.types import (
    FluentDecl,
    PluginError_Failed,
    PluginError_InvalidConfig,
    PluginError_InvalidInput,
    WorldVocabulary,
)

# What `init` and `declare` learned, kept for `extract` (one instance per run).
threshold = 1.0
layout = None


class FluentExtractor(exports.FluentExtractor):
    def init(self, config):
        global threshold
        settings = dict(config)
        unknown = sorted(set(settings) - {"threshold"})
        if unknown:
            raise Err(PluginError_InvalidConfig(f"unknown setting `{unknown[0]}` (known: threshold)"))
        text = settings.get("threshold", "1.0")
        try:
            value = float(text)
        except ValueError:
            raise Err(PluginError_InvalidConfig(f"setting `threshold` = `{text}` is not a number"))
        if not value > 0.0:
            raise Err(PluginError_InvalidConfig("`threshold` must be positive"))
        threshold = value
        log.log(log.Level.INFO, f"near-extractor (Python): threshold {threshold} m")

    def declare(self, vocabulary: WorldVocabulary):
        global layout
        for name in ("x", "y"):
            if name not in vocabulary.attributes:
                raise Err(PluginError_InvalidInput(f"the world has no `{name}` attribute"))
        n = len(vocabulary.objects)
        stride = len(vocabulary.attributes)
        layout = (n, stride, vocabulary.attributes.index("x"), vocabulary.attributes.index("y"))
        # One fluent per ordered pair (a, b), a != b, in row-major order.
        return [FluentDecl("Near", [a, b]) for a in range(n) for b in range(n) if a != b]

    def extract(self, previous, current):
        if layout is None:
            raise Err(PluginError_Failed("`extract` called before `declare`"))
        n, stride, x, y = layout
        if len(current) != n * stride:
            raise Err(PluginError_InvalidInput(
                f"state has {len(current)} values, the world declares {n * stride}"))
        pos = [(current[o * stride + x], current[o * stride + y]) for o in range(n)]
        words, index = [], 0
        for a in range(n):
            for b in range(n):
                if a == b:
                    continue
                if math.hypot(pos[a][0] - pos[b][0], pos[a][1] - pos[b][1]) < threshold:
                    while len(words) <= index // 64:
                        words.append(0)
                    words[index // 64] |= 1 << (index % 64)
                index += 1
        return words
