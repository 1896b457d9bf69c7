"""Result files are replaced whole or not at all."""
import os

import pytest

from healdem.io import atomic_path


def test_success_replaces_the_file_with_ordinary_permissions(tmp_path):
    target = tmp_path / "sub" / "result.txt"
    with atomic_path(target) as tmp:
        tmp.write_text("new")
        assert not target.exists()  # nothing visible until the body completes
    assert target.read_text() == "new"
    umask = os.umask(0)
    os.umask(umask)
    assert target.stat().st_mode & 0o777 == 0o666 & ~umask
    assert [p.name for p in target.parent.iterdir()] == ["result.txt"]


def test_failure_leaves_the_old_file_and_no_temporary(tmp_path):
    target = tmp_path / "result.txt"
    target.write_text("old")
    with pytest.raises(RuntimeError):
        with atomic_path(target) as tmp:
            tmp.write_text("half")
            raise RuntimeError("interrupted")
    assert target.read_text() == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["result.txt"]


def test_a_users_file_where_a_lock_would_go_is_never_truncated_nor_removed(tmp_path):
    """The lock beside an output folder (.<name>.lock) is healdem's only when it holds a pid or
    nothing; a user's file of that name is refused, left as it was."""
    from healdem.io import exclusive, lock_beside

    mine = lock_beside(tmp_path / "run")
    mine.write_text("secret\n")
    with pytest.raises(ValueError, match=r"\.run\.lock exists and is not healdem's lock file"):
        with exclusive(mine, f"results folder {tmp_path / 'run'}"):
            pass
    assert mine.read_text() == "secret\n"
    stale = lock_beside(tmp_path / "other")
    stale.write_text("12345")  # a killed holder's: taken over, then removed at the end
    with exclusive(stale, "x"):
        assert stale.read_text() == str(os.getpid())
    assert not stale.exists()
    with pytest.raises(ValueError, match="results folder /proc/x: its lock file /proc/.x.lock cannot be made"):
        with exclusive(lock_beside("/proc/x"), "results folder /proc/x"):
            pass
