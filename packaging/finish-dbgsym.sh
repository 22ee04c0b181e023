#!/bin/sh
# Finishes a -dbgsym package as dh_strip makes one: md5sums of its own files (CPack writes
# absolute build paths there) and /usr/share/doc/PACKAGE-dbgsym as a link to the package's
# documents (its copyright and changelog). Run by CPack after it made the packages
# (packaging/dbgsym.cmake); arguments: the .ddeb files.
set -eu
for ddeb in "$@"; do
    work=$(mktemp -d)
    dpkg-deb -R "$ddeb" "$work/root"
    pkg=$(sed -n 's/^Package: //p' "$work/root/DEBIAN/control")
    main=${pkg%-dbgsym}
    mkdir -p "$work/root/usr/share/doc"
    ln -sfn "$main" "$work/root/usr/share/doc/$pkg"
    (cd "$work/root" && find usr -type f -print0 | sort -z | xargs -0 md5sum) >"$work/root/DEBIAN/md5sums"
    chmod 644 "$work/root/DEBIAN/md5sums"
    dpkg-deb --root-owner-group -Zxz -b "$work/root" "$ddeb" >/dev/null
    rm -rf "$work"
done
