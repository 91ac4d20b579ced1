"""The compiled-kernel cache (fem.jit): keyed on the sources of the kernel modules."""

import numba

from fem import jit


def write(folder, name, text):
    (folder / name).write_text(text)


def test_cache_folder_is_keyed_on_the_kernel_sources():
    assert numba.config.CACHE_DIR.endswith(f"kernels-{jit._kernel_sources_digest()}")


def test_digest_follows_kernel_modules_only(tmp_path):
    """Editing a module that uses fem.jit changes the digest (numba alone would keep serving
    a kernel compiled against its old version); editing any other module does not."""
    write(tmp_path, "kernels.py", "from fem.jit import kernel\nA = 1\n")
    write(tmp_path, "plain.py", "B = 1\n")
    before = jit._kernel_sources_digest([tmp_path])
    assert jit._kernel_sources_digest([tmp_path]) == before
    write(tmp_path, "plain.py", "B = 2\n")
    assert jit._kernel_sources_digest([tmp_path]) == before
    write(tmp_path, "kernels.py", "from fem.jit import kernel\nA = 2\n")
    assert jit._kernel_sources_digest([tmp_path]) != before
