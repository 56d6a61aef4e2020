"""The cluster from Python: submit runs and studies to a coordinator, watch them, list,
cancel, delete and export them.

It speaks the project's gRPC API through the Rust client compiled into the extension, the
one ``mfprc submit / watch / export`` use, rather than Python stubs generated with grpcio:
the same token, TLS and mutual-TLS handling, the same reconnecting watch, the same export
files and the same error messages, and nothing to generate or keep in step with
``proto/`` when installing. (Any gRPC client can still speak to the coordinator directly: it
serves reflection, v1 and v1alpha.)
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from pathlib import Path
from typing import Any, Union

from . import _native

__all__ = ["Client", "Event"]

PathLike = Union[str, "os.PathLike[str]"]
#: One event of a watched run, a dict with ``kind``:
#: ``snapshot`` (``run``: the run's summary as it is now; first, and after a reconnect),
#: ``progress`` (``generation``, ``done``, ``total``), ``generation`` (``stats``: a completed
#: generation's objective statistics and hypervolume), ``ended`` (``run``: the final summary;
#: the last event), ``lost`` (``why``, ``reconnect_for_s``) and ``reconnected`` (``after_s``).
Event = dict[str, Any]


class Client:
    """A connection to a coordinator.

    Args:
        coordinator: its address (``http://host:port``, ``https://host:port`` or
            ``host:port``); default ``$MFPRC_COORDINATOR`` or ``http://127.0.0.1:50051``.
        token: the shared token, if it requires one (default ``$MFPRC_TOKEN``).
        token_file: a file whose first line is the token, instead of ``token``.
        tls_ca: the CA certificate (PEM) of the coordinator's TLS certificate.
        tls_domain: the name to check in its certificate.
        tls_cert, tls_key: a client certificate and key for mutual TLS.

    Raises:
        MfprcError: the coordinator cannot be reached, or the arguments do not go together.
    """

    def __init__(
        self,
        coordinator: str | None = None,
        *,
        token: str | None = None,
        token_file: PathLike | None = None,
        tls_ca: PathLike | None = None,
        tls_domain: str | None = None,
        tls_cert: PathLike | None = None,
        tls_key: PathLike | None = None,
    ) -> None:
        env = os.environ
        if coordinator is None:
            coordinator = env.get("MFPRC_COORDINATOR", "http://127.0.0.1:50051")
        if token is None and token_file is None:
            token = env.get("MFPRC_TOKEN")

        def path(p: PathLike | None) -> str | None:
            return None if p is None else os.fspath(p)

        self._native = _native.Client(
            coordinator,
            token,
            path(token_file),
            path(tls_ca),
            tls_domain,
            path(tls_cert),
            path(tls_key),
        )

    @property
    def coordinator(self) -> str:
        """The address this client talks to."""
        return self._native.coordinator

    def submit(
        self,
        spec: str | os.PathLike[str],
        subject: bytes | PathLike | None = None,
        *,
        idempotency_key: str | None = None,
    ) -> int:
        """Submits a run spec and answers the run id.

        Args:
            spec: the spec as TOML text, or a :class:`pathlib.Path` (or other path object,
                not a plain string) to a spec file, as ``mfprc submit FILE`` takes.
            subject: a study's trained subject: its bytes (``Subject.to_bytes()``) or a
                ``.subject`` file.
            idempotency_key: submitting again with the same key and spec answers the run the
                first submit created (default a fresh key).

        Raises:
            MfprcError: the coordinator refused the spec (naming the field) or is unreachable.
        """
        text = Path(spec).read_text() if isinstance(spec, os.PathLike) else spec
        data: bytes | None
        if subject is None or isinstance(subject, bytes):
            data = subject
        else:
            data = Path(subject).read_bytes()
        return self._native.submit(text, data, idempotency_key)

    def watch(self, run_id: int, reconnect_for: float = 300.0) -> Iterator[Event]:
        """The events of a run until it ends (see :data:`Event`). A watch cut off (the
        network, a coordinator restart) reconnects by itself for up to ``reconnect_for``
        seconds since it was last connected.

        Raises:
            Disconnected: it could not reconnect in time.
            MfprcError: no such run, or not allowed.
        """
        return iter(self._native.watch(run_id, reconnect_for))

    def wait(self, run_id: int, reconnect_for: float = 300.0) -> dict[str, Any]:
        """Follows a run to its end and answers its final summary.

        Raises:
            RunFailed: the run failed (``mfprc watch`` exits 3).
            RunCancelled: it was cancelled (exit 4).
            Disconnected: the watch was cut off for longer than ``reconnect_for`` (exit 5).
        """
        watch = self._native.watch(run_id, reconnect_for)
        end: dict[str, Any] | None = None
        for event in watch:
            if event["kind"] == "ended":
                end = event["run"]
        watch.check_end()
        assert end is not None
        return end

    def runs(self) -> list[dict[str, Any]]:
        """Every run the coordinator holds, as summaries (id, name, kind, state, progress)."""
        return self._native.runs()

    def show(self, run_id: int) -> dict[str, Any]:
        """One run's summary."""
        return self._native.show(run_id)

    def results(self, run_id: int) -> dict[str, Any]:
        """A run's results as ``mfprc show --json`` prints them, every evaluation included."""
        return self._native.results(run_id)

    def cancel(self, run_id: int) -> dict[str, Any]:
        """Cancels a run and answers its summary."""
        return self._native.cancel(run_id)

    def delete(self, run_id: int) -> None:
        """Deletes a run and everything stored of it."""
        self._native.delete(run_id)

    def export(self, run_id: int, out: PathLike) -> Path:
        """Writes a run's files into ``out`` as ``mfprc export`` does (an evolution's
        ``front.csv``, ``population.csv``, ``evaluations.csv``, ``results.json``; a study's
        ``study.csv``, ``study.json``, ...), ready for :func:`mfprc.load_run` or
        :func:`mfprc.load_study`; answers ``out``."""
        self._native.export(run_id, os.fspath(out))
        return Path(out)

    def health(self, service: str = "") -> str:
        """The coordinator's health status (``SERVING``, ``NOT_SERVING``, ...)."""
        return self._native.health(service)

    def __repr__(self) -> str:
        return f"Client({self.coordinator!r})"
