# yamllint rules for deploy/ (tests/deploy/static_test.sh).
extends: default
rules:
  line-length:
    max: 120
  document-start: disable
  comments:
    min-spaces-from-content: 1
  truthy:
    check-keys: false
