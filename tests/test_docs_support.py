"""The docs' offline inventories and the notebooks' teaching helpers."""

from __future__ import annotations

import importlib.util
import posixpath
import sys
from pathlib import Path

import matplotlib
import pytest

matplotlib.use("Agg")
import matplotlib.pyplot as plt
from sphinx.util.inventory import InventoryFile

ROOT = Path(__file__).resolve().parent.parent


def _module(name: str, path: Path):
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    return module


inventories = _module("make_inventories", ROOT / "docs" / "make_inventories.py")
teaching = _module("teaching", ROOT / "notebooks" / "teaching.py")


@pytest.mark.parametrize("key", sorted(inventories.INVENTORIES))
def test_committed_inventory_is_what_the_generator_writes(key):
    project, version, _, entries = inventories.INVENTORIES[key]
    committed = (ROOT / "docs" / "inventories" / f"{key}.inv").read_bytes()
    expected = inventories.inventory(project, version, entries)
    assert committed == expected, "run python docs/make_inventories.py"


def test_sphinx_reads_the_inventories_back():
    _, _, base, _ = inventories.INVENTORIES["numpy"]
    with open(ROOT / "docs" / "inventories" / "numpy.inv", "rb") as f:
        inv = InventoryFile.load(f, base, posixpath.join)
    data = inv.data if hasattr(inv, "data") else inv
    def uri(role, name):
        item = data[role][name]
        return item.uri if hasattr(item, "uri") else item[2]

    generator = "reference/random/generator.html#numpy.random.Generator"
    assert uri("py:class", "numpy.random.Generator") == base + generator
    assert uri("py:function", "numpy.linalg.pinv") == (
        base + "reference/generated/numpy.linalg.pinv.html#numpy.linalg.pinv")


def test_readable_raises_small_text_and_keeps_large():
    fig, ax = plt.subplots()
    ax.set_title("title", fontsize=7)
    ax.text(0, 0, "big", fontsize=14)
    teaching.readable(fig)
    sizes = {t.get_text(): t.get_fontsize() for t in fig.findobj(matplotlib.text.Text) if t.get_text()}
    assert sizes["title"] == 10 and sizes["big"] == 14
    assert min(sizes.values()) >= 10
    plt.close(fig)


def test_legend_handles_name_the_parts_and_refuse_unknown_ones():
    labels = [h.get_label() for h in teaching.legend_handles("base", "goal", "obstacles")]
    assert labels == ["base $x_0$", "goal $G$", "obstacles $S$"]
    with pytest.raises(ValueError, match=r"parts: expected some of .*, got \['elbow'\]"):
        teaching.legend_handles("elbow")


def test_sliders_draw_the_defaults_without_a_front_end(monkeypatch):
    calls = []
    monkeypatch.setenv("PFIK_STATIC_WIDGETS", "1")
    teaching.sliders(lambda spacing=0.15, n=3: calls.append((spacing, n)), spacing=None, n=None)
    assert calls == [(0.15, 3)]


def test_sliders_draw_each_static_setting_over_the_defaults(monkeypatch):
    calls = []
    monkeypatch.setenv("PFIK_STATIC_WIDGETS", "1")

    def draw(spacing=0.15, n=3):
        calls.append((spacing, n))

    teaching.sliders(draw, static=[{"spacing": 0.05}, {"n": 7}], spacing=None, n=None)
    assert calls == [(0.05, 3), (0.15, 7)]
    with pytest.raises(ValueError, match=r"static: \['sigma'\] are not parameters of draw"):
        teaching.sliders(draw, static=[{"sigma": 0.1}], spacing=None)
