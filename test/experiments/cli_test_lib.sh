# Sourced by the experiment binaries' command-line tests. Set `program` (the
# binary) and `failures=0` first.
#
# expect_error <expected message fragment> <flags...>: exit status 2 (1 for
# gflags' own errors, such as an unknown flag, which exits 1 by itself) and
# the fragment in the output.
expect_error() {
  expected="$1"
  shift
  output=$("$program" --plot=false --progress=false "$@" 2>&1)
  status=$?
  if [ "$status" -ne 2 ] && ! { [ "$status" -eq 1 ] && printf '%s' "$output" | grep -q '^ERROR: '; }; then
    echo "FAIL: $* exited $status, expected 2: $output"
    failures=$((failures + 1))
  elif ! printf '%s' "$output" | grep -qF -- "$expected"; then
    echo "FAIL: $*: expected '$expected' in: $output"
    failures=$((failures + 1))
  else
    echo "ok: $* -> $output"
  fi
}

# expect_files <dir> <files...>: each exists and is not empty.
expect_files() {
  base="$1"
  shift
  for file in "$@"; do
    if [ ! -s "$base/$file" ]; then
      echo "FAIL: $file was not written"
      failures=$((failures + 1))
    fi
  done
}

# expect_run <log> <what> <flags...>: the program succeeds; its output goes to
# <log> (printed on failure).
expect_run() {
  log="$1"
  what="$2"
  shift 2
  if ! "$program" "$@" > "$log" 2>&1; then
    echo "FAIL: $what:"
    cat "$log"
    failures=$((failures + 1))
  fi
}

# expect_grep <fixed string> <file> <what is wrong otherwise>.
expect_grep() {
  grep -qF -- "$1" "$2" || {
    echo "FAIL: $3"
    failures=$((failures + 1))
  }
}
