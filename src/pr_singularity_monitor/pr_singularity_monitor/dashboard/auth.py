"""The reset token: created at first start (random, mode 0600), compared in constant time."""

from __future__ import annotations

import hmac
import os
import pathlib
import secrets


def load_or_create(path: pathlib.Path) -> str:
    """The token in path; a new random one (mode 0600) when the file does not exist. A token
    file readable by group or others is refused (OSError): anyone on the host could clear a
    stop with it."""
    try:
        fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
    except FileExistsError:
        mode = path.stat().st_mode & 0o077
        if mode:
            raise PermissionError(f"{path} is readable by others (mode {oct(path.stat().st_mode & 0o777)}); "
                                  "chmod 600 it") from None
        token = path.read_text().strip()
        if len(token) < 16:
            raise ValueError(f"{path}: the token is shorter than 16 characters")
        return token
    token = secrets.token_urlsafe(32)
    with os.fdopen(fd, "w") as fh:
        fh.write(token + "\n")
    return token


def authorized(header: str | None, token: str) -> bool:
    """`Authorization: Bearer <token>` (the scheme in any case, RFC 7235), the token compared
    in constant time."""
    scheme, _, credentials = (header or "").strip().partition(" ")
    if scheme.lower() != "bearer" or not credentials.strip():
        return False
    return hmac.compare_digest(credentials.strip().encode(), token.encode())
