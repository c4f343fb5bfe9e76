"""Shim: call the bench function named by ``params.step`` ("module:function").

Named inputs, outputs, ``log`` and ``params.kwargs`` become its keyword arguments,
so every step can also be called from Python with plain paths.
"""
import importlib

sm = snakemake  # noqa: F821  (unpickled by snakemake's preamble, which puts bench/ on sys.path)

module, name = sm.params.step.split(":")
func = getattr(importlib.import_module(module), name)
kwargs = {**dict(sm.input.items()), **dict(sm.output.items()), **sm.params.get("kwargs", {})}
if sm.log:
    kwargs["log"] = sm.log[0]
func(**kwargs)
