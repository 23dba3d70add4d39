# expect: scene
# message: mapping
- [1, 2, 3]
