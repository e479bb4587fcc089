% An existing Prolog knowledge base, loaded by posplan unchanged: facts, recursion,
% lists, arithmetic and negation as failure. `posplan check examples/prolog_kb/family.pl`
% compiles it; `posplan compile examples/prolog_kb/family.pl --prolog out.pl` writes it back.

:- dynamic visited/1.

parent(tom, bob).
parent(tom, liz).
parent(bob, ann).
parent(bob, pat).
parent(pat, jim).

ancestor(A, D) :- parent(A, D).
ancestor(A, D) :- parent(A, P), ancestor(P, D).

descendants(A, Ds) :- collect(A, [A], Ds).

collect(_, Seen, []) :- \+ more(Seen).
collect(A, Seen, [D | Ds]) :- more_of(A, Seen, D), collect(A, [D | Seen], Ds).

more(Seen) :- member_of(X, Seen), parent(X, Y), \+ member_of(Y, Seen).
more_of(_, Seen, Y) :- member_of(X, Seen), parent(X, Y), \+ member_of(Y, Seen).

member_of(X, [X | _]).
member_of(X, [_ | T]) :- member_of(X, T).

generation(tom, 0).
generation(C, N) :- parent(P, C), generation(P, M), N is M + 1.
