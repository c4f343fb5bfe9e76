"""The test cluster's /run/slurm/conf link: a stale one is recognised.

A test cluster killed before its clean-up leaves the link behind; nested
`srun`s inside later test jobs then read that dead cluster's config and fail
with "Unable to contact slurm controller".  These checks use a link in a
temporary folder, never the real /run/slurm/conf.
"""
import socket

import cluster as slurm_cluster


def _conf_text(port: int) -> str:
    header = slurm_cluster.SLURM_CONF_TEMPLATE.splitlines()[0]
    return f"{header}\nClusterName=t1\nSlurmctldPort={port}\n"


def _link_to(tmp_path, target):
    link = tmp_path / "conf"
    link.symlink_to(target)
    return link


def test_link_to_missing_folder_is_stale(tmp_path):
    assert slurm_cluster._is_stale_test_link(_link_to(tmp_path, tmp_path / "gone"))


def test_link_to_dead_test_controller_is_stale(tmp_path):
    with socket.socket() as s:  # a port that nobody listens on once closed
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    d = tmp_path / "cl"
    d.mkdir()
    (d / "slurm.conf").write_text(_conf_text(port))
    assert slurm_cluster._is_stale_test_link(_link_to(tmp_path, d))


def test_link_to_live_test_controller_is_kept(tmp_path):
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen()
        d = tmp_path / "cl"
        d.mkdir()
        (d / "slurm.conf").write_text(_conf_text(s.getsockname()[1]))
        assert not slurm_cluster._is_stale_test_link(_link_to(tmp_path, d))


def test_foreign_config_is_kept(tmp_path):
    d = tmp_path / "site"
    d.mkdir()
    (d / "slurm.conf").write_text("ClusterName=site\nSlurmctldPort=1\n")
    assert not slurm_cluster._is_stale_test_link(_link_to(tmp_path, d))
