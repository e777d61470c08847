#!/usr/bin/env bash
# Debian packages for offscreen rendering (Mesa EGL, OSMesa), the report test (Chromium), the
# certificate of the tcps test (openssl), and the speech acoustic hearing's callers say (LibriVox
# readings and spoken numbers, alsa-utils' spoken clips, the espeak-ng and flite voices).
# Run as root on Debian/Ubuntu; elsewhere it prints what to install and exits 0.
set -u
packages="libegl1 libgl1-mesa-dri libosmesa6 chromium openssl pocketsphinx-testdata alsa-utils espeak-ng flite"
if [ "$(id -u)" != 0 ] || ! command -v apt-get >/dev/null 2>&1; then
  echo "install these system packages for rendering, the browser test and speech: $packages"
  exit 0
fi
dpkg -s $packages >/dev/null 2>&1 && exit 0
apt-get install -y -q $packages >/dev/null 2>&1 || { apt-get update -q >/dev/null && apt-get install -y -q $packages >/dev/null; }
