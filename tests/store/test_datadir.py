"""The data directory: one server at a time, bodies kept by content."""

import hashlib
import subprocess
import sys

import pytest

from store import DataDirectory, DataDirectoryBusyError, StoreError


def test_a_second_holder_is_refused_with_the_first_ones_pid(tmp_path):
    first = DataDirectory(tmp_path)
    first.lock()
    # flock is per open file: a second open in this process conflicts like another process.
    with pytest.raises(DataDirectoryBusyError, match=r"pid \d+"):
        DataDirectory(tmp_path).lock()
    first.unlock()
    second = DataDirectory(tmp_path)
    second.lock()
    second.unlock()


def test_a_killed_holder_leaves_no_stale_lock(tmp_path):
    with subprocess.Popen(
        [sys.executable, "-c",
         "import sys, time; from store import DataDirectory; DataDirectory(sys.argv[1]).lock();"
         "print('locked', flush=True); time.sleep(60)", str(tmp_path)],
        stdout=subprocess.PIPE, text=True,
    ) as holder:  # fmt: skip
        assert holder.stdout.readline().strip() == "locked"
        with pytest.raises(DataDirectoryBusyError):
            DataDirectory(tmp_path).lock()
        holder.kill()
    after = DataDirectory(tmp_path)
    after.lock()
    after.unlock()


def test_a_supervisors_workers_hold_the_lock_it_took_and_a_second_server_is_refused(tmp_path):
    supervisor = DataDirectory(tmp_path)
    descriptor = supervisor.lock()
    # A worker inherits the descriptor (softroom serve --workers, web.supervisor) and adopts it.
    with subprocess.Popen(
        [sys.executable, "-c",
         "import sys, time; from store import DataDirectory; "
         "DataDirectory(sys.argv[1]).adopt(int(sys.argv[2])); print('adopted', flush=True); "
         "time.sleep(60)", str(tmp_path), str(descriptor)],
        stdout=subprocess.PIPE, text=True, pass_fds=(descriptor,),
    ) as worker:  # fmt: skip
        assert worker.stdout.readline().strip() == "adopted"
        supervisor.unlock()  # the supervisor gone: its worker still holds the directory
        with pytest.raises(DataDirectoryBusyError):
            DataDirectory(tmp_path).lock()
        worker.kill()
    after = DataDirectory(tmp_path)
    after.lock()
    after.unlock()


def test_only_a_descriptor_of_the_directorys_lock_is_adopted(tmp_path):
    other = tmp_path / "other"
    other.write_text("")
    with open(other) as file, pytest.raises(StoreError, match="is not"):
        DataDirectory(tmp_path / "data").adopt(file.fileno())
    with pytest.raises(StoreError, match="no inherited lock"):
        DataDirectory(tmp_path / "data").adopt(987654)


def test_servers_sharing_a_database_share_the_directory_and_keep_one_on_sqlite_out(tmp_path):
    first, second = DataDirectory(tmp_path), DataDirectory(tmp_path)
    first.lock(shared=True)
    second.lock(shared=True)  # two machines' workers on one PostgreSQL, one bodies volume
    with pytest.raises(DataDirectoryBusyError):
        DataDirectory(tmp_path).lock()
    first.unlock()
    second.unlock()


def test_a_body_is_kept_once_by_its_hash_and_read_back(tmp_path):
    directory = DataDirectory(tmp_path)
    data = b"solid cube\nendsolid\n"
    digest = directory.store_body(data)
    assert digest == hashlib.sha256(data).hexdigest()
    assert directory.store_body(data) == digest
    assert directory.read_body(digest) == data
    assert [p.name for p in (tmp_path / "bodies").iterdir()] == [digest]


def test_a_missing_or_changed_body_is_a_clear_error(tmp_path):
    directory = DataDirectory(tmp_path)
    digest = directory.store_body(b"mesh")
    directory.body_path(digest).write_bytes(b"other")
    with pytest.raises(StoreError, match="was changed"):
        directory.read_body(digest)
    directory.body_path(digest).unlink()
    with pytest.raises(StoreError, match="is missing"):
        directory.read_body(digest)
    with pytest.raises(StoreError, match="not a body hash"):
        directory.read_body("../../etc/passwd")


def test_a_store_holds_its_directory_until_closed(tmp_path):
    from store import Store

    store = Store(tmp_path)
    with pytest.raises(DataDirectoryBusyError):
        Store(tmp_path)
    store.close()
    Store(tmp_path).close()
