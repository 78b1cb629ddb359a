"""The numba cache guard: caches go when any source changes, and only then."""

from virtualwheel._kernel_cache import STAMP_NAME, drop_stale_kernel_caches


def _tree(tmp_path):
    pkg = tmp_path / "pkg"
    (pkg / "dem" / "__pycache__").mkdir(parents=True)
    (pkg / "dem" / "kernels.py").write_text("def f(): pass\n")
    (pkg / "dem" / "contact.py").write_text("def law(): return 1\n")
    return pkg


def _caches(pkg):
    for name in ("kernels.f-3.py311.nbi", "kernels.f-3.py311.1.nbc"):
        (pkg / "dem" / "__pycache__" / name).write_bytes(b"x")


def _left(pkg):
    return sorted(p.name for p in pkg.rglob("__pycache__/*.nb[ic]"))


def test_caches_without_a_stamp_are_dropped(tmp_path):
    pkg = _tree(tmp_path)
    _caches(pkg)
    assert drop_stale_kernel_caches(pkg)
    assert _left(pkg) == []
    assert (pkg / "__pycache__" / STAMP_NAME).exists()


def test_caches_of_the_same_sources_are_kept(tmp_path):
    pkg = _tree(tmp_path)
    drop_stale_kernel_caches(pkg)
    _caches(pkg)
    assert not drop_stale_kernel_caches(pkg)
    assert len(_left(pkg)) == 2


def test_a_change_in_a_called_module_drops_every_cache(tmp_path):
    # the kernel's own file is unchanged: numba alone would keep its cache
    pkg = _tree(tmp_path)
    drop_stale_kernel_caches(pkg)
    _caches(pkg)
    (pkg / "dem" / "contact.py").write_text("def law(): return 2\n")
    assert drop_stale_kernel_caches(pkg)
    assert _left(pkg) == []
    _caches(pkg)
    assert not drop_stale_kernel_caches(pkg)


def test_a_new_or_renamed_module_counts_as_a_change(tmp_path):
    pkg = _tree(tmp_path)
    drop_stale_kernel_caches(pkg)
    _caches(pkg)
    (pkg / "dem" / "contact.py").rename(pkg / "dem" / "law.py")
    assert drop_stale_kernel_caches(pkg)
