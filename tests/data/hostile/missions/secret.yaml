password: SECRET-hunter2
user: root
home: /root
