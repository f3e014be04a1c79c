#!/usr/bin/env bash
# Fetches the photo textures and furniture models the synthetic data generator uses
# (`src/synth/furniture.rs`, `src/synth/photos.rs`) into DIR (default data/synth-assets):
#
#   DIR/furniture/<library>/PluginFurnitureCatalog.properties + OBJ/MTL/JPEG/PNG files
#       the five model libraries of Debian's `sweethome3d-furniture` (each .sh3f is a zip);
#   DIR/textures/sh3d/*.jpg + DefaultTexturesCatalog.properties
#       the photo textures inside `sweethome3d.jar` of Debian's `sweethome3d`, with the
#       catalogue giving each texture's real-world size;
#   DIR/SOURCES.md
#       where each file came from and under which licence.
#
# Idempotent: a library or the texture folder already extracted is left alone, and .deb files
# already in DIR/debs or $SH3D_DEB_CACHE (default /var/tmp/sh3d) are not downloaded again;
# downloaded ones go to DIR/debs and are deleted once everything is extracted. Needs dpkg,
# unzip and, for the download, apt-get (run as root on a fresh Debian machine; it runs
# `apt-get update` when the first download attempt fails).
set -euo pipefail

DIR="${1:-data/synth-assets}"
FURNITURE_DEB_NAME=sweethome3d-furniture
APP_DEB_NAME=sweethome3d
# Where .deb files downloaded earlier may be (also searched: DIR/debs).
CACHE="${SH3D_DEB_CACHE:-/var/tmp/sh3d}"

for tool in dpkg unzip; do
    if ! command -v "$tool" >/dev/null; then
        echo "fetch-synth-assets: '$tool' is missing (apt-get install $tool)" >&2
        exit 1
    fi
done

mkdir -p "$DIR/debs" "$DIR/furniture" "$DIR/textures/sh3d"
DIR="$(cd "$DIR" && pwd)"

# find_deb NAME: prints the path of a NAME_*.deb in DIR/debs or the cache, if any.
find_deb() {
    local f
    for f in "$DIR/debs/$1"_*.deb "$CACHE/$1"_*.deb; do
        [ -f "$f" ] && { echo "$f"; return 0; }
    done
    return 1
}

# get_deb NAME: prints the path of NAME's .deb, downloading it into DIR/debs when needed.
get_deb() {
    local name="$1" deb
    if deb="$(find_deb "$name")"; then
        echo "using $deb" >&2
        echo "$deb"
        return 0
    fi
    command -v apt-get >/dev/null || { echo "fetch-synth-assets: no $name .deb and no apt-get" >&2; exit 1; }
    echo "downloading $name with apt-get download" >&2
    # apt-get download writes into the current folder, and as root it drops to the _apt user,
    # which must be able to write there.
    chmod 0777 "$DIR/debs" 2>/dev/null || true
    if ! (cd "$DIR/debs" && apt-get download "$name" >&2); then
        echo "apt-get download failed; running apt-get update and retrying" >&2
        apt-get update >&2
        (cd "$DIR/debs" && apt-get download "$name" >&2)
    fi
    find_deb "$name" || { echo "fetch-synth-assets: apt-get did not produce a $name .deb" >&2; exit 1; }
}

TMP="$(mktemp -d)"
trap 'rm -rf "$TMP"' EXIT

# --- Furniture libraries ---------------------------------------------------------------------
need_furniture=0
for lib in BlendSwap-CC-0 BlendSwap-CC-BY KatorLegaz Reallusion Scopia; do
    [ -f "$DIR/furniture/$lib/PluginFurnitureCatalog.properties" ] || need_furniture=1
done
if [ "$need_furniture" = 1 ]; then
    deb="$(get_deb "$FURNITURE_DEB_NAME")"
    dpkg -x "$deb" "$TMP/furniture"
    cp "$TMP/furniture/usr/share/doc/sweethome3d-furniture/copyright" "$DIR/furniture/COPYRIGHT.debian"
    for sh3f in "$TMP"/furniture/usr/share/sweethome3d/furniture/*.sh3f; do
        lib="$(basename "$sh3f" .sh3f)"
        out="$DIR/furniture/$lib"
        if [ -f "$out/PluginFurnitureCatalog.properties" ]; then
            echo "furniture/$lib: already extracted"
            continue
        fi
        rm -rf "$out.partial"
        mkdir -p "$out.partial"
        unzip -q -o "$sh3f" -d "$out.partial"
        # Extracted under a temporary name and renamed, so an interrupted run is redone.
        rm -rf "$out"
        mv "$out.partial" "$out"
        models="$(grep -ac '^model#' "$out/PluginFurnitureCatalog.properties" || true)"
        echo "furniture/$lib: extracted $models models"
    done
else
    echo "furniture: all five libraries already extracted"
fi

# --- Photo textures --------------------------------------------------------------------------
tex="$DIR/textures/sh3d"
if [ -f "$tex/DefaultTexturesCatalog.properties" ] && ls "$tex"/*.jpg >/dev/null 2>&1; then
    echo "textures/sh3d: already extracted"
else
    deb="$(get_deb "$APP_DEB_NAME")"
    dpkg -x "$deb" "$TMP/app"
    jar="$TMP/app/usr/share/sweethome3d/sweethome3d.jar"
    unzip -q -o -j "$jar" 'com/eteks/sweethome3d/io/resources/textures/*.jpg' \
        com/eteks/sweethome3d/io/DefaultTexturesCatalog.properties -d "$tex"
    cp "$TMP/app/usr/share/doc/sweethome3d/copyright" "$tex/COPYRIGHT.debian"
    echo "textures/sh3d: extracted $(ls "$tex"/*.jpg | wc -l) textures"
fi

# --- Sources and licences --------------------------------------------------------------------
cat >"$DIR/SOURCES.md" <<'EOF'
# Synthetic-data assets: sources and licences

Fetched by `scripts/fetch-synth-assets.sh`; not redistributed with cylstereo. Every file keeps
the licence of its source; models licensed CC-BY need attribution of their creator (the
`creator#N` lines of each `PluginFurnitureCatalog.properties`, and BlendSwap's per-model
`BLENDSWAP_LICENSE.txt`) in anything published with images rendered from them.

- `furniture/BlendSwap-CC-0/`: BlendSwap models collected by Emmanuel Puybaret / eTeks,
  from Debian package `sweethome3d-furniture` 1.8. Licence: CC0 1.0.
- `furniture/BlendSwap-CC-BY/`: the BlendSwap contributors, from `sweethome3d-furniture` 1.8.
  Licence: CC-BY-3.0.
- `furniture/KatorLegaz/`: Andrew Kator & Jennifer Legaz, from `sweethome3d-furniture` 1.8.
  Licence: CC-BY-3.0-US.
- `furniture/Reallusion/`: Reallusion, from `sweethome3d-furniture` 1.8. Licence: CC-BY-3.0-US.
- `furniture/Scopia/`: Scopia Visual Interfaces Systems, from `sweethome3d-furniture` 1.8.
  Licence: CC-BY-3.0.
- `textures/sh3d/`: `com/eteks/sweethome3d/io/resources/textures/*.jpg` and
  `DefaultTexturesCatalog.properties` of `sweethome3d.jar`, Debian package `sweethome3d` 7.0.2
  (Emmanuel Puybaret / eTeks). Licence: GPL-2+ (Debian's copyright file; the catalogue itself
  says "GNU GPL / CC-BY 3.0").

The Debian copyright files are copied beside them (`furniture/COPYRIGHT.debian`,
`textures/sh3d/COPYRIGHT.debian`).

Photo crops of panoramas are made at run time (`synth::photos::crops_from_panorama`) from the
CC0 Poly Haven HDRIs already in the repository (`assets/samples/*.exr`, from the npm package
`@pmndrs/assets` 1.7.0); nothing is fetched for them.
EOF
echo "wrote $DIR/SOURCES.md"
# Everything is extracted, so packages this script downloaded are no longer needed.
if ls "$DIR"/debs/*.deb >/dev/null 2>&1; then
    rm -f "$DIR"/debs/*.deb
    echo "removed the downloaded .deb files"
fi
rmdir "$DIR/debs" 2>/dev/null || true
echo "done: $DIR ($(du -sh "$DIR" | cut -f1))"
