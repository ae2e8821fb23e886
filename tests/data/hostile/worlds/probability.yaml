failures:
  navigation: 2
