#!/usr/bin/env bash
# make deb: a Debian package of a staged install (make stage: PREFIX=/usr
# under DESTDIR). Depends on the Debian packages that hold the shared
# libraries the programs load (found with dpkg -S, as dpkg-shlibdeps would).
#   tools/make-deb.sh STAGE OUTDIR VERSION
set -euo pipefail
stage=$1 out=$2 version=$3
cd "$(dirname "$0")/.."
arch=$(dpkg --print-architecture)
deps=()
for lib in $(for b in "$stage"/usr/bin/*; do ldd "$b"; done | awk '/=> \//{print $3}' | sort -u); do
  pkg=$(dpkg -S "$(readlink -f "$lib")" 2>/dev/null | head -1 | cut -d: -f1) || true
  [[ -z $pkg ]] && pkg=$(dpkg -S "$lib" 2>/dev/null | head -1 | cut -d: -f1) || true
  [[ -n $pkg ]] && deps+=("$pkg")
done
depends=$(printf '%s\n' "${deps[@]}" | sort -u | paste -sd, | sed 's/,/, /g')
root="$out/root"
rm -rf "$root" && mkdir -p "$root" "$out"
cp -a "$stage"/. "$root"/
# As Debian ships programs: without debug information (the staged tree keeps it).
strip --strip-unneeded "$root"/usr/bin/* "$root"/usr/libexec/uwmp/* 2> /dev/null || true
strip --strip-debug "$root"/usr/lib/*.a
mkdir -p "$root/DEBIAN"
size=$(du -sk "$root" | cut -f1)
sed -e "s|@VERSION@|$version|" -e "s|@ARCH@|$arch|" -e "s|@DEPENDS@|$depends|" -e "s|@SIZE@|$size|" \
  packaging/control.in > "$root/DEBIAN/control"
deb="$out/uwmp_${version}_${arch}.deb"
dpkg-deb --build --root-owner-group "$root" "$deb" > /dev/null
echo "deb: $deb (Depends: $depends)"
